/// @file planners.hpp
/// @brief The baselines: uniformly random actions, a classical shape-aware greedy planner
/// (each robot heads by breadth-first search in configuration space to the nearest
/// uncovered coverable cell, avoiding the cells the others reserve) and the robots' own
/// next-step plans followed as they are.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "decpomdp/random.hpp"
#include "decpomdp/smorphi/controller.hpp"
#include "decpomdp/smorphi/dynamics.hpp"

namespace decpomdp::smorphi {

/// @brief A uniformly random action among those a mask row allows.
/// @param allowed The row (at least one flag set: the worlds' masks never clear them all).
/// @param rng The generator.
/// @return The action.
inline int random_allowed(std::span<const std::uint8_t> allowed, Rng& rng) {
  std::size_t count = 0;
  for (std::uint8_t a : allowed) count += a != 0 ? 1 : 0;
  auto pick = rng.uniform_int(count);
  for (std::size_t a = 0; a < allowed.size(); ++a) {
    if (allowed[a] != 0 && pick-- == 0) return static_cast<int>(a);
  }
  return 0;
}

/// @brief Uniformly random actions (among the allowed ones when the action mask is on).
class RandomController final : public Controller {
 public:
  /// @brief The name.
  /// @return "random".
  [[nodiscard]] std::string name() const override { return "random"; }
  /// @brief Reseeds the generator.
  /// @param seed The episode's controller seed.
  void reset(std::uint64_t seed) override { rng_.reseed(seed); }
  /// @brief One uniformly random allowed action per robot.
  /// @param decision The step's inputs (the mask is used).
  /// @param actions Receives the actions.
  void act(const Decision& decision, std::span<int> actions) override {
    for (std::size_t r = 0; r < actions.size(); ++r) actions[r] = random_allowed(decision.allowed(r), rng_);
  }

 private:
  Rng rng_{0};
};

/// @brief The planned action a robot observed: the next-step option's one-hot that ends its
/// observation (MapReconstruction::planned_action()).
/// @param observation The robot's observation (of a world with the next-step option).
/// @param actions Its number of actions (the one-hot's length).
/// @return The action, or nothing if the robot has no plan (all zero).
[[nodiscard]] inline std::optional<int> observed_plan(std::span<const float> observation, std::size_t actions) {
  const auto plan = observation.last(actions);
  const auto planned = std::ranges::find(plan, 1.0f);
  if (planned == plan.end()) return std::nullopt;
  return static_cast<int>(planned - plan.begin());
}

/// @brief The robots' own next-step plans, followed as they are: a decentralised baseline
/// that knows only what the robots know (MapReconstruction::planned_action()). Each robot
/// takes its planned action, read from the planned-action one-hot that ends its observation
/// (so the world needs the next-step option), or a uniformly random allowed action when it
/// has no plan.
class PlanFollower final : public Controller {
 public:
  /// @brief The name.
  /// @return "plan".
  [[nodiscard]] std::string name() const override { return "plan"; }
  /// @brief Reseeds the generator of the actions without a plan.
  /// @param seed The episode's controller seed.
  void reset(std::uint64_t seed) override { rng_.reseed(seed); }
  /// @brief Each robot's planned action, or a random allowed one.
  /// @param decision The step's inputs (observations with the planned action, and the mask).
  /// @param actions Receives the actions.
  void act(const Decision& decision, std::span<int> actions) override {
    for (std::size_t r = 0; r < actions.size(); ++r) {
      const auto planned = observed_plan(decision.observation(r), decision.action_count);
      actions[r] = planned ? *planned : random_allowed(decision.allowed(r), rng_);
    }
  }

 private:
  Rng rng_{0};
};

/// @brief Settings of the greedy planner.
struct GreedyOptions {
  /// @brief When a robot finds no useful action, the chance that it makes a random legal
  /// move instead of waiting (breaks symmetric deadlocks between robots).
  double unstick_probability = 0.5;
  /// @brief Steps of a robot's path that the robots planned after it keep clear of.
  std::size_t reserved_steps = 6;
  /// @brief Steps a robot may go without a coverage goal (waiting or making way) before it
  /// plans first, ahead of the robots it has been making way for.
  int frustration = 3;
  /// @brief Steps without new coverage after which the team is considered stuck.
  int patience = 20;
  /// @brief Most joint states one coupled search of two robots may expand.
  std::size_t joint_budget = 200000;
  /// @brief While stuck and without a coupled plan, the chance per step that a robot makes a
  /// random legal move instead of its planned one.
  double shake_probability = 0.3;
};

/// @brief The classical baseline: a centralised, shape-aware greedy coverage planner with
/// full knowledge of the world.
///
/// Every step the robots plan one after another (in index order, except that a robot that
/// has been making way for GreedyOptions::frustration steps goes first). A robot searches breadth-first over
/// placements (anchor x shape), by moves and reconfigurations, for the nearest placement
/// that covers an uncovered coverable cell no earlier robot is heading for, and takes the
/// first action of that path; it then reserves the cells of the path's next few steps
/// (footprints and reconfiguration workspaces), which the robots planned after it avoid.
///
/// The first action always agrees with the robots planned before: it avoids their new
/// cells and workspaces and the current cells of the robots not planned yet, so the world
/// accepts every planned move. A robot whose best first step needs another robot to move
/// away lets that robot plan first, then follows it. Beyond the first step a search avoids
/// the dynamic obstacles, the other robots and the reserved cells; failing that it ignores
/// the robots planned later (they make way); a robot standing on reserved cells then steps
/// out of them by the shortest way; failing all that it searches on the static map alone. A robot with no
/// useful action waits with an action the world surely rejects (there is no "stay", so
/// waiting costs the illegal-move reward) or, with GreedyOptions::unstick_probability,
/// makes a random legal move.
///
/// Priorities and reservations can lock robots out of each other's way in tight rooms (one
/// must leave through the cells the other occupies). When coverage has not grown for
/// GreedyOptions::patience steps, the planner searches breadth-first over the joint
/// placements of two robots (the others and the dynamic obstacles held fixed) for a
/// coordinated sequence after which one of them covers a new cell, and the pair follows it
/// while it stays legal. Without such a plan each robot makes a random legal move with
/// GreedyOptions::shake_probability instead of planning.
class GreedyController final : public Controller {
 public:
  /// @brief A planner with the given settings.
  /// @param options The settings.
  explicit GreedyController(GreedyOptions options = {}) : options_(options) {}

  /// @brief The name.
  /// @return "greedy".
  [[nodiscard]] std::string name() const override { return "greedy"; }
  /// @brief Reseeds the tie-breaking generator.
  /// @param seed The episode's controller seed.
  void reset(std::uint64_t seed) override {
    rng_.reseed(seed);
    frustrated_.clear();
    last_covered_ = 0;
    stalled_ = 0;
    joint_.clear();
    joint_cooldown_ = 0;
  }

  /// @brief Plans one action per robot.
  /// @param decision The step's inputs (the world and robots are used).
  /// @param actions Receives the actions.
  void act(const Decision& decision, std::span<int> actions) override {
    const WorldState& s = decision.world;
    prepare(*s.map);
    ++step_epoch_;
    stalled_ = s.covered_count > last_covered_ ? 0 : stalled_ + 1;
    last_covered_ = s.covered_count;
    const std::size_t n = s.robots();
    planned_.assign(n, 0);
    visiting_.assign(n, 0);
    frustrated_.resize(n, 0);
    if (joint_cooldown_ > 0) --joint_cooldown_;
    if (stalled_ == 0) joint_.clear();
    if (joint_.empty() && n >= 2 && stalled_ >= options_.patience && joint_cooldown_ == 0) find_joint_plan(decision);
    if (!joint_.empty() && !follow_joint_plan(decision, actions)) {
      joint_.clear();
      joint_cooldown_ = options_.patience;
    }
    // Robots that have made way for a while go first; otherwise index order.
    order_.resize(n);
    for (std::size_t r = 0; r < n; ++r) order_[r] = r;
    std::stable_sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) {
      return (frustrated_[a] >= options_.frustration) > (frustrated_[b] >= options_.frustration);
    });
    for (const std::size_t r : order_) {
      if (planned_[r] == 0) plan(decision, r, actions);
    }
  }

 private:
  enum class Fit : std::uint8_t { sure, conditional, rejected, conflicting };

  // How much a search beyond the first step avoids.
  enum class Care : std::uint8_t {
    everyone,  // dynamic obstacles, the robots not planned yet, the planned ones' paths
    earlier,   // the same, but the robots not planned yet are ignored (they make way)
    escape,    // like earlier, but reserved paths may be crossed (to get out of them)
    nothing,   // only the planned robots' paths (not obstacles, not unplanned robots)
  };

  // What a search looks for.
  enum class Goal : std::uint8_t {
    unclaimed,  // an uncovered coverable cell no earlier robot heads for
    any,        // any uncovered coverable cell
    clear,      // a placement off the reserved cells (to make way)
  };

  struct Choice {
    int action = -1;
    std::int64_t goal = -1;  // placement id of the goal, or -1
  };

  void prepare(const MapData& map) {
    // The arrays are scratch (stamped with epochs), so they only need the right sizes. The
    // address alone is not enough: a map freed after one episode may be replaced by another
    // of a different size at the same address.
    const std::size_t placements = map.cells() * map.shapes().size();
    if (prepared_for_ == &map && seen_.size() == placements && taken_.size() == map.cells()) return;
    prepared_for_ = &map;
    seen_.assign(placements, 0);
    first_.assign(placements, 0);
    parent_.assign(placements, -1);
    via_.assign(placements, -1);
    taken_.assign(map.cells(), 0);
    swept_.assign(map.cells(), 0);
    claimed_.assign(map.cells(), 0);
    reserved_.assign(map.cells(), 0);
    parked_.assign(map.cells(), 0);
    queue_.clear();
    queue_.reserve(placements);
    path_.reserve(placements);
    search_epoch_ = 0;
    step_epoch_ = 0;
  }

  [[nodiscard]] bool unplanned_other(std::size_t robot, std::uint8_t occ) const noexcept {
    return occ != 0 && occ != dynamic_mark && occ != robot + 1 && planned_[occ - 1U] == 0;
  }

  // How the world will treat a robot's proposal given the robots planned so far; `waits_for`
  // collects the unplanned robots whose cells a conditional proposal enters.
  Fit classify(const WorldState& s, std::size_t robot, const Proposal& p, std::span<std::int32_t> cells,
               std::uint64_t* waits_for = nullptr) const {
    if (!passes_first_check(s, robot, p, cells)) return Fit::rejected;
    const MapData& map = *s.map;
    bool conditional = false;
    for (std::size_t k = 0; k < map.modules(); ++k) {
      const auto c = static_cast<std::size_t>(cells[k]);
      if (taken_[c] == step_epoch_ || swept_[c] == step_epoch_) return Fit::conflicting;
      const std::uint8_t occ = s.occupancy[c];
      if (unplanned_other(robot, occ)) {
        conditional = true;
        if (waits_for != nullptr) *waits_for |= std::uint64_t{1} << (occ - 1U);
      }
    }
    if (p.kind == Proposal::Kind::reconfigure) {
      const auto origin = static_cast<std::int32_t>(map.grid().index(s.poses[robot].anchor));
      for (std::int32_t d : map.workspace_deltas(p.transition)) {
        if (taken_[static_cast<std::size_t>(origin + d)] == step_epoch_) return Fit::conflicting;
      }
    }
    return conditional ? Fit::conditional : Fit::sure;
  }

  // Whether a placement beyond the first step is usable.
  [[nodiscard]] bool clear_beyond_first(const WorldState& s, std::size_t robot, const Proposal& p, const Pose& from,
                                        Care care) const noexcept {
    const MapData& map = *s.map;
    // Two or more steps ahead the planned robots are on their reserved paths (or parked
    // where they wait), no longer where this step takes them.
    const auto blocked = [&](std::size_t c) {
      if (parked_[c] == step_epoch_) return true;
      if (care == Care::nothing) return reserved_[c] == step_epoch_;
      const std::uint8_t occ = s.occupancy[c];
      if (occ == dynamic_mark) return true;
      if (care == Care::everyone && unplanned_other(robot, occ)) return true;
      return care != Care::escape && reserved_[c] == step_epoch_;
    };
    const auto base = static_cast<std::int32_t>(map.grid().index(p.to.anchor));
    const std::int32_t* deltas = map.footprint_deltas(p.to.shape);
    for (std::size_t k = 0; k < map.modules(); ++k) {
      if (blocked(static_cast<std::size_t>(base + deltas[k]))) return false;
    }
    if (p.kind == Proposal::Kind::reconfigure) {
      const auto origin = static_cast<std::int32_t>(map.grid().index(from.anchor));
      for (std::int32_t d : map.workspace_deltas(p.transition)) {
        if (blocked(static_cast<std::size_t>(origin + d))) return false;
      }
    }
    return true;
  }

  [[nodiscard]] bool on_reserved(const WorldState& s, std::size_t id) const noexcept {
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    const auto anchor = static_cast<std::int32_t>(id % n);
    const std::int32_t* deltas = map.footprint_deltas(id / n);
    for (std::size_t k = 0; k < map.modules(); ++k) {
      if (reserved_[static_cast<std::size_t>(anchor + deltas[k])] == step_epoch_) return true;
    }
    return false;
  }

  [[nodiscard]] bool is_goal(const WorldState& s, std::size_t id, Goal goal) const noexcept {
    if (goal == Goal::clear) return !on_reserved(s, id);
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    const auto anchor = static_cast<std::int32_t>(id % n);
    const std::int32_t* deltas = map.footprint_deltas(id / n);
    for (std::size_t k = 0; k < map.modules(); ++k) {
      const auto c = static_cast<std::size_t>(anchor + deltas[k]);
      if (map.coverable(c) && s.covered[c] == 0 && (goal == Goal::any || claimed_[c] != step_epoch_)) return true;
    }
    return false;
  }

  // Breadth-first search from the robot's placement for the nearest goal placement.
  Choice search(const Decision& d, std::size_t robot, Care care, Goal goal, bool allow_conditional) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const Robot& agent = d.robots[robot];
    const std::size_t n = map.cells();
    ++search_epoch_;
    const Pose start = s.poses[robot];
    const std::size_t root = map.placement(start.shape, start.anchor);
    queue_.clear();
    // The start is not marked seen: a path may come back to it (to reconfigure there once
    // a neighbour has moved out of the workspace).
    queue_.push_back(static_cast<std::int32_t>(root));
    std::array<std::int32_t, max_modules> cells{};
    for (std::size_t q = 0; q < queue_.size(); ++q) {
      const auto u = static_cast<std::size_t>(queue_[q]);
      const Pose pose{map.grid().cell(u % n), u / n};
      const bool first_step = q == 0;
      Choice found;
      // The static map's placement graph; the dynamic obstacles and the robots are judged below.
      for_each_step(map.shapes(), pose.shape, pose.anchor, agent.reconfigurable(), map.static_view(), [&](const Step& step) {
        if (found.action >= 0) return;
        const Proposal p = proposal_of(step);
        const std::size_t v = map.placement(step.shape, step.anchor);
        if (seen_[v] == search_epoch_) return;
        if (first_step) {
          const Fit fit = classify(s, robot, p, cells);
          if (fit != Fit::sure && !(allow_conditional && fit == Fit::conditional)) return;
        } else if (!clear_beyond_first(s, robot, p, pose, care)) {
          return;
        }
        seen_[v] = search_epoch_;
        first_[v] = first_step ? static_cast<std::int8_t>(step.action) : first_[u];
        parent_[v] = static_cast<std::int32_t>(u);
        via_[v] = step.reconfigures() ? static_cast<std::int32_t>(step.transition) : -1;
        if (is_goal(s, v, goal)) {
          found = {first_[v], static_cast<std::int64_t>(v)};
          return;
        }
        queue_.push_back(static_cast<std::int32_t>(v));
      });
      if (found.action >= 0) return found;
    }
    return {};
  }

  // The searches in order of preference: a target of its own while avoiding everything,
  // then ignoring the robots not planned yet; out of the earlier robots' way if it stands
  // in it; a target someone else heads for, without getting in anyone's way; finally any
  // target through dynamic obstacles and unplanned robots (still off the reserved cells).
  Choice choose(const Decision& d, std::size_t robot, bool allow_conditional) {
    const WorldState& s = d.world;
    for (const Care care : {Care::everyone, Care::earlier}) {
      const Choice c = search(d, robot, care, Goal::unclaimed, allow_conditional);
      if (c.action >= 0) return c;
    }
    const Pose& pose = s.poses[robot];
    if (on_reserved(s, s.map->placement(pose.shape, pose.anchor))) {
      Choice c = search(d, robot, Care::escape, Goal::clear, allow_conditional);
      if (c.action >= 0) {
        c.goal = -1;  // not a coverage goal: claim and reserve nothing
        return c;
      }
    }
    for (const auto& [care, goal] : {std::pair{Care::everyone, Goal::any}, std::pair{Care::nothing, Goal::unclaimed},
                                     std::pair{Care::nothing, Goal::any}}) {
      const Choice c = search(d, robot, care, goal, allow_conditional);
      if (c.action >= 0) return c;
    }
    return {};
  }

  // Plans one robot (and first, recursively, the robots it would follow).
  void plan(const Decision& d, std::size_t robot, std::span<int> actions) {
    const WorldState& s = d.world;
    const Robot& agent = d.robots[robot];
    visiting_[robot] = 1;
    std::array<std::int32_t, max_modules> cells{};
    if (stalled_ >= options_.patience && joint_.empty() && rng_.uniform01() < options_.shake_probability) {
      const int shake = random_sure_action(d, robot);
      if (shake >= 0) {
        commit(d, robot, shake, -1);
        actions[robot] = shake;
        visiting_[robot] = 0;
        planned_[robot] = 1;
        return;
      }
    }
    Choice choice = choose(d, robot, true);
    if (choice.action >= 0) {
      std::uint64_t waits_for = 0;
      const Proposal p = agent.propose(s.poses[robot], choice.action);
      if (classify(s, robot, p, cells, &waits_for) == Fit::conditional) {
        for (std::size_t k = 0; k < s.robots(); ++k) {
          if ((waits_for >> k & 1U) != 0 && planned_[k] == 0 && visiting_[k] == 0) plan(d, k, actions);
        }
        choice = choose(d, robot, false);
      }
    }
    int action = choice.action;
    if (action < 0) action = fallback(d, robot);
    frustrated_[robot] = choice.action >= 0 && choice.goal >= 0 ? 0 : frustrated_[robot] + 1;
    commit(d, robot, action, choice.action >= 0 ? choice.goal : -1);
    actions[robot] = action;
    visiting_[robot] = 0;
    planned_[robot] = 1;
  }

  // Records what the robot's action takes this step, claims its goal and reserves its path.
  void commit(const Decision& d, std::size_t robot, int action, std::int64_t goal) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    std::array<std::int32_t, max_modules> cells{};
    const Proposal p = d.robots[robot].propose(s.poses[robot], action);
    const Fit fit = classify(s, robot, p, cells);
    if (fit != Fit::sure) {
      for (std::int32_t c : s.robot_cells(robot)) taken_[static_cast<std::size_t>(c)] = step_epoch_;
    }
    if (fit != Fit::rejected) {
      for (std::size_t k = 0; k < map.modules(); ++k) taken_[static_cast<std::size_t>(cells[k])] = step_epoch_;
    }
    if (fit == Fit::sure && p.kind == Proposal::Kind::reconfigure) {
      const auto origin = static_cast<std::int32_t>(map.grid().index(s.poses[robot].anchor));
      for (std::int32_t dl : map.workspace_deltas(p.transition)) swept_[static_cast<std::size_t>(origin + dl)] = step_epoch_;
    }
    if (goal < 0) {
      // No path to follow: the robot is taken to stay where this step leaves it.
      const auto& where = fit == Fit::sure ? std::span<const std::int32_t>(cells.data(), map.modules()) : s.robot_cells(robot);
      for (std::int32_t c : where) parked_[static_cast<std::size_t>(c)] = step_epoch_;
      return;
    }
    const auto g = static_cast<std::size_t>(goal);
    const auto anchor = static_cast<std::int32_t>(g % n);
    const std::int32_t* deltas = map.footprint_deltas(g / n);
    for (std::size_t k = 0; k < map.modules(); ++k) claimed_[static_cast<std::size_t>(anchor + deltas[k])] = step_epoch_;
    // Reserve the first steps of the path (the search's parent links still describe it).
    const Pose& start = s.poses[robot];
    const std::size_t root = map.placement(start.shape, start.anchor);
    path_.clear();
    for (std::size_t v = g; v != root; v = static_cast<std::size_t>(parent_[v])) path_.push_back(static_cast<std::int32_t>(v));
    path_.push_back(static_cast<std::int32_t>(root));
    std::reverse(path_.begin(), path_.end());
    const std::size_t steps = std::min(path_.size(), options_.reserved_steps + 1);
    for (std::size_t k = 0; k < steps; ++k) {
      const auto v = static_cast<std::size_t>(path_[k]);
      const auto a = static_cast<std::int32_t>(v % n);
      const std::int32_t* dl = map.footprint_deltas(v / n);
      for (std::size_t m = 0; m < map.modules(); ++m) reserved_[static_cast<std::size_t>(a + dl[m])] = step_epoch_;
      if (k > 0 && via_[v] >= 0) {
        const auto origin = static_cast<std::int32_t>(path_[k - 1] % static_cast<std::int32_t>(n));
        for (std::int32_t w : map.workspace_deltas(static_cast<std::size_t>(via_[v]))) {
          reserved_[static_cast<std::size_t>(origin + w)] = step_epoch_;
        }
      }
    }
  }

  // A uniformly random action the world surely accepts, preferring those that keep off
  // the earlier robots' reserved cells; -1 if there is none.
  int random_sure_action(const Decision& d, std::size_t robot) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const Robot& agent = d.robots[robot];
    std::array<std::int32_t, max_modules> cells{};
    std::vector<int>& sure = scratch_;
    sure.clear();
    std::size_t off_reserved = 0;
    for (int a = 0; a < static_cast<int>(agent.action_count()); ++a) {
      const Proposal p = agent.propose(s.poses[robot], a);
      if (classify(s, robot, p, cells) != Fit::sure) continue;
      if (on_reserved(s, map.placement(p.to.shape, p.to.anchor))) {
        sure.push_back(a);
      } else {
        sure.insert(sure.begin() + static_cast<std::ptrdiff_t>(off_reserved++), a);
      }
    }
    if (sure.empty()) return -1;
    const std::size_t pool = off_reserved > 0 ? off_reserved : sure.size();
    return sure[static_cast<std::size_t>(rng_.uniform_int(pool))];
  }

  // No useful action: wait with a surely rejected action, or (sometimes, or when no action
  // is surely rejected) make a random move the world surely accepts.
  int fallback(const Decision& d, std::size_t robot) {
    const WorldState& s = d.world;
    const Robot& agent = d.robots[robot];
    std::array<std::int32_t, max_modules> cells{};
    int wait = -1;
    for (int a = 0; a < static_cast<int>(agent.action_count()) && wait < 0; ++a) {
      if (classify(s, robot, agent.propose(s.poses[robot], a), cells) == Fit::rejected) wait = a;
    }
    const bool unstick = rng_.uniform01() < options_.unstick_probability;
    if (unstick || wait < 0) {
      const int move = random_sure_action(d, robot);
      if (move >= 0) return move;
    }
    if (wait >= 0) return wait;
    return 0;  // every action conflicts: the world rejects it and the robot stays
  }

  // ------------------------------------------------------------------ coupled planning

  // One robot's option in the joint search: where it goes (or that it waits).
  struct Option {
    int action = -1;                             // -1: wait
    std::size_t to = 0;                          // placement after the step
    std::array<std::int32_t, max_modules> cells{};
    const std::vector<std::int32_t>* workspace = nullptr;  // reconfiguration workspace deltas
    std::int32_t origin = 0;                     // anchor index the workspace is relative to
  };

  struct JointStep {
    int first = -1;   // action of pair_[0] (-1: wait)
    int second = -1;  // action of pair_[1]
  };

  [[nodiscard]] static bool meets(const std::int32_t* a, const std::int32_t* b, std::size_t m) noexcept {
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = 0; j < m; ++j) {
        if (a[i] == b[j]) return true;
      }
    }
    return false;
  }
  [[nodiscard]] static bool workspace_meets(const Option& o, const std::int32_t* cells, std::size_t m) noexcept {
    if (o.workspace == nullptr) return false;
    for (std::int32_t d : *o.workspace) {
      for (std::size_t j = 0; j < m; ++j) {
        if (o.origin + d == cells[j]) return true;
      }
    }
    return false;
  }

  // The static map with the dynamic obstacles and (with hold_others) every robot but the
  // pair held fixed: the MapView of the coupled search.
  struct HeldView {
    const WorldState* s;
    std::size_t r;
    std::size_t other;
    bool hold_others;
    [[nodiscard]] bool fixed(std::size_t c) const noexcept {
      const std::uint8_t occ = s->occupancy[c];
      return occ == dynamic_mark || (hold_others && occ != 0 && occ != r + 1 && occ != other + 1);
    }
    [[nodiscard]] bool fits(std::size_t shape, Cell anchor) const noexcept {
      const MapData& map = *s->map;
      if (!map.placement_legal(shape, anchor)) return false;
      const auto base = static_cast<std::int32_t>(map.grid().index(anchor));
      for (std::size_t k = 0; k < map.modules(); ++k) {
        if (fixed(static_cast<std::size_t>(base + map.footprint_deltas(shape)[k]))) return false;
      }
      return true;
    }
    [[nodiscard]] bool clear(std::size_t transition, Cell anchor) const noexcept {
      const MapData& map = *s->map;
      if (!map.workspace_free(transition, anchor)) return false;
      const auto origin = static_cast<std::int32_t>(map.grid().index(anchor));
      for (std::int32_t d : map.workspace_deltas(transition)) {
        if (fixed(static_cast<std::size_t>(origin + d))) return false;
      }
      return true;
    }
  };

  // The options of robot r at placement `from`, with every cell other than the pair's
  // (robots, dynamic obstacles) held fixed.
  void options_at(const WorldState& s, const Robot& agent, std::size_t r, std::size_t other, std::size_t from,
                  bool may_wait, bool hold_others, std::vector<Option>& out) const {
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    const std::size_t m = map.modules();
    out.clear();
    const Pose pose{map.grid().cell(from % n), from / n};
    if (may_wait) {
      Option w;
      w.to = from;
      const auto base = static_cast<std::int32_t>(from % n);
      for (std::size_t k = 0; k < m; ++k) w.cells[k] = base + map.footprint_deltas(pose.shape)[k];
      out.push_back(w);
    }
    const HeldView view{&s, r, other, hold_others};
    for_each_step(map.shapes(), pose.shape, pose.anchor, agent.reconfigurable(), view, [&](const Step& step) {
      Option o;
      o.action = step.action;
      o.to = map.placement(step.shape, step.anchor);
      const auto base = static_cast<std::int32_t>(o.to % n);
      for (std::size_t k = 0; k < m; ++k) o.cells[k] = base + map.footprint_deltas(step.shape)[k];
      if (step.reconfigures()) {
        o.workspace = &map.workspace_deltas(step.transition);
        o.origin = static_cast<std::int32_t>(from % n);
      }
      out.push_back(o);
    });
  }

  [[nodiscard]] static bool compatible(const Option& a, const std::int32_t* a_now, const Option& b,
                                       const std::int32_t* b_now, std::size_t m) noexcept {
    if (a.action < 0 && b.action < 0) return false;  // both waiting gets nowhere
    if (meets(a.cells.data(), b.cells.data(), m)) return false;
    if (workspace_meets(a, b_now, m) || workspace_meets(a, b.cells.data(), m)) return false;
    return !(workspace_meets(b, a_now, m) || workspace_meets(b, a.cells.data(), m));
  }

  [[nodiscard]] bool covers_new(const WorldState& s, std::size_t id) const noexcept {
    return is_goal(s, id, Goal::any);
  }

  // Breadth-first search over the joint placements of robots a and b; on success fills joint_.
  // With hold_others the other robots are fixed obstacles, else they are expected to make way.
  bool search_jointly(const Decision& d, std::size_t a, std::size_t b, bool hold_others) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    const std::size_t m = map.modules();
    const std::size_t places = n * map.shapes().size();
    if (places * places > max_joint_states) return false;
    if (joint_seen_.size() != places * places) {
      joint_seen_.assign(places * places, 0);
      joint_parent_.assign(places * places, -1);
      joint_move_.assign(places * places, JointStep{});
      joint_epoch_ = 0;
    }
    ++joint_epoch_;
    const auto place = [&](std::size_t r) { return map.placement(s.poses[r].shape, s.poses[r].anchor); };
    const std::size_t start = place(a) * places + place(b);
    const auto can_wait_now = [&](std::size_t r) {
      std::array<std::int32_t, max_modules> cells{};
      for (int k = 0; k < static_cast<int>(d.robots[r].action_count()); ++k) {
        if (!passes_first_check(s, r, d.robots[r].propose(s.poses[r], k), cells)) return true;
      }
      return false;
    };
    const bool wait_a = can_wait_now(a);
    const bool wait_b = can_wait_now(b);
    joint_queue_.clear();
    joint_queue_.push_back(static_cast<std::int64_t>(start));
    joint_seen_[start] = joint_epoch_;
    std::vector<Option>& oa = options_a_;
    std::vector<Option>& ob = options_b_;
    std::int64_t found = -1;
    for (std::size_t q = 0; q < joint_queue_.size() && q < options_.joint_budget && found < 0; ++q) {
      const auto u = static_cast<std::size_t>(joint_queue_[q]);
      const std::size_t pa = u / places;
      const std::size_t pb = u % places;
      options_at(s, d.robots[a], a, b, pa, q > 0 || wait_a, hold_others, oa);
      options_at(s, d.robots[b], b, a, pb, q > 0 || wait_b, hold_others, ob);
      std::array<std::int32_t, max_modules> now_a{};
      std::array<std::int32_t, max_modules> now_b{};
      for (std::size_t k = 0; k < m; ++k) {
        now_a[k] = static_cast<std::int32_t>(pa % n) + map.footprint_deltas(pa / n)[k];
        now_b[k] = static_cast<std::int32_t>(pb % n) + map.footprint_deltas(pb / n)[k];
      }
      for (const Option& x : oa) {
        for (const Option& y : ob) {
          if (!compatible(x, now_a.data(), y, now_b.data(), m)) continue;
          const std::size_t v = x.to * places + y.to;
          if (joint_seen_[v] == joint_epoch_) continue;
          joint_seen_[v] = joint_epoch_;
          joint_parent_[v] = static_cast<std::int64_t>(u);
          joint_move_[v] = JointStep{x.action, y.action};
          if (covers_new(s, x.to) || covers_new(s, y.to)) {
            found = static_cast<std::int64_t>(v);
            break;
          }
          joint_queue_.push_back(static_cast<std::int64_t>(v));
        }
        if (found >= 0) break;
      }
    }
    if (found < 0) return false;
    joint_.clear();
    for (auto v = static_cast<std::size_t>(found); v != start; v = static_cast<std::size_t>(joint_parent_[v])) {
      joint_.push_back(joint_move_[v]);
    }
    std::reverse(joint_.begin(), joint_.end());
    joint_next_ = 0;
    pair_ = {a, b};
    return true;
  }

  // Tries pairs of robots, each robot with its nearest neighbours first; first with the
  // other robots held where they are, then expecting them to make way.
  void find_joint_plan(const Decision& d) {
    const WorldState& s = d.world;
    const std::size_t n = s.robots();
    for (const bool hold_others : {true, false}) {
      int tries = 0;
      for (std::size_t a = 0; a < n && tries < max_joint_tries; ++a) {
        std::vector<std::size_t>& near = scratch_robots_;
        near.clear();
        for (std::size_t b = a + 1; b < n; ++b) near.push_back(b);
        const Cell ca = s.poses[a].anchor;
        std::stable_sort(near.begin(), near.end(), [&](std::size_t x, std::size_t y) {
          const Cell cx = s.poses[x].anchor;
          const Cell cy = s.poses[y].anchor;
          return std::abs(cx.x - ca.x) + std::abs(cx.y - ca.y) < std::abs(cy.x - ca.x) + std::abs(cy.y - ca.y);
        });
        for (std::size_t b : near) {
          if (tries++ >= max_joint_tries) break;
          if (search_jointly(d, a, b, hold_others)) {
            joint_waited_ = 0;
            return;
          }
        }
      }
      if (n == 2) break;  // with two robots there is nobody else to hold
    }
    joint_cooldown_ = options_.patience;
  }

  // The pair's option for one planned step in the real world: false if a dynamic obstacle
  // or the map forbids it now; `third` is set when another robot is in the way.
  bool realise(const Decision& d, std::size_t r, int wanted, Option& opt, int& act, bool& third) const {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const std::size_t m = map.modules();
    const Robot& agent = d.robots[r];
    std::array<std::int32_t, max_modules> cells{};
    opt = Option{};
    if (wanted < 0) {
      act = -1;
      for (int k = 0; k < static_cast<int>(agent.action_count()) && act < 0; ++k) {
        if (!passes_first_check(s, r, agent.propose(s.poses[r], k), cells)) act = k;
      }
      const auto own = s.robot_cells(r);
      std::copy(own.begin(), own.end(), opt.cells.begin());
      return act >= 0;
    }
    act = wanted;
    opt.action = wanted;
    const Proposal p = agent.propose(s.poses[r], wanted);
    if (p.kind == Proposal::Kind::unavailable || !map.placement_legal(p.to.shape, p.to.anchor)) return false;
    const auto base = static_cast<std::int32_t>(map.grid().index(p.to.anchor));
    for (std::size_t k = 0; k < m; ++k) opt.cells[k] = base + map.footprint_deltas(p.to.shape)[k];
    const auto other_robot = [&](std::int32_t c) {
      const std::uint8_t occ = s.occupancy[static_cast<std::size_t>(c)];
      return occ != 0 && occ != dynamic_mark && occ != pair_[0] + 1 && occ != pair_[1] + 1;
    };
    for (std::size_t k = 0; k < m; ++k) third = third || other_robot(opt.cells[k]);
    if (p.kind == Proposal::Kind::reconfigure) {
      // The workspace offsets are only valid where the workspace is on the map and free.
      if (!map.workspace_free(p.transition, s.poses[r].anchor)) return false;
      opt.workspace = &map.workspace_deltas(p.transition);
      opt.origin = static_cast<std::int32_t>(map.grid().index(s.poses[r].anchor));
      for (std::int32_t dl : *opt.workspace) third = third || other_robot(opt.origin + dl);
    }
    if (third) return true;
    return passes_first_check(s, r, p, cells);
  }

  // Plays the next joint step for the pair if the world allows it (waiting while a third
  // robot is in the way); plans the pair first so the other robots see what it takes, and
  // reserves the pair's next steps so they make way.
  bool follow_joint_plan(const Decision& d, std::span<int> actions) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const std::size_t m = map.modules();
    if (joint_next_ >= joint_.size()) return false;
    const JointStep step = joint_[joint_next_];
    std::array<Option, 2> opt{};
    std::array<int, 2> act{};
    bool third = false;
    if (!realise(d, pair_[0], step.first, opt[0], act[0], third) ||
        !realise(d, pair_[1], step.second, opt[1], act[1], third)) {
      return false;
    }
    if (third) {
      // Wait for the other robot to make way (it sees the reservations below).
      if (++joint_waited_ > options_.patience) return false;
      for (std::size_t i = 0; i < 2; ++i) {
        if (!realise(d, pair_[i], -1, opt[i], act[i], third)) return false;
      }
    } else {
      const auto now0 = s.robot_cells(pair_[0]);
      const auto now1 = s.robot_cells(pair_[1]);
      if (!compatible(opt[0], now0.data(), opt[1], now1.data(), m)) return false;
      ++joint_next_;
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t r = pair_[i];
      actions[r] = act[i];
      planned_[r] = 1;
      for (std::size_t k = 0; k < m; ++k) taken_[static_cast<std::size_t>(opt[i].cells[k])] = step_epoch_;
      if (opt[i].action < 0) {
        for (std::int32_t c : s.robot_cells(r)) taken_[static_cast<std::size_t>(c)] = step_epoch_;
      }
      if (opt[i].workspace != nullptr) {
        for (std::int32_t dl : *opt[i].workspace) swept_[static_cast<std::size_t>(opt[i].origin + dl)] = step_epoch_;
      }
    }
    reserve_joint_path(d);
    if (joint_next_ >= joint_.size()) joint_.clear();
    return true;
  }

  // Reserves the cells of the pair's next planned steps (footprints and workspaces).
  void reserve_joint_path(const Decision& d) {
    const WorldState& s = d.world;
    const MapData& map = *s.map;
    const std::size_t n = map.cells();
    const std::size_t m = map.modules();
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t r = pair_[i];
      Pose pose = s.poses[r];
      for (std::int32_t c : s.robot_cells(r)) reserved_[static_cast<std::size_t>(c)] = step_epoch_;
      const std::size_t end = std::min(joint_.size(), joint_next_ + options_.reserved_steps + 1);
      for (std::size_t k = joint_next_ > 0 ? joint_next_ - 1 : 0; k < end; ++k) {
        const int a = i == 0 ? joint_[k].first : joint_[k].second;
        if (a < 0) continue;
        const Proposal p = d.robots[r].propose(pose, a);
        if (!map.placement_legal(p.to.shape, p.to.anchor)) break;
        if (p.kind == Proposal::Kind::reconfigure) {
          if (!map.workspace_free(p.transition, pose.anchor)) break;
          const auto origin = static_cast<std::int32_t>(map.grid().index(pose.anchor));
          for (std::int32_t dl : map.workspace_deltas(p.transition)) reserved_[static_cast<std::size_t>(origin + dl)] = step_epoch_;
        }
        pose = p.to;
        const auto base = static_cast<std::int32_t>(map.grid().index(pose.anchor));
        for (std::size_t q = 0; q < m; ++q) {
          reserved_[static_cast<std::size_t>(base + map.footprint_deltas(pose.shape)[q]) % n] = step_epoch_;
        }
      }
    }
  }

  static constexpr std::size_t max_joint_states = std::size_t{1} << 22;
  static constexpr int max_joint_tries = 6;

  GreedyOptions options_;
  Rng rng_{0};
  const MapData* prepared_for_ = nullptr;
  std::vector<std::uint32_t> seen_;
  std::vector<std::int8_t> first_;
  std::vector<std::int32_t> parent_;
  std::vector<std::int32_t> via_;
  std::vector<std::uint32_t> taken_;
  std::vector<std::uint32_t> swept_;
  std::vector<std::uint32_t> claimed_;
  std::vector<std::uint32_t> reserved_;
  std::vector<std::uint32_t> parked_;
  std::vector<std::uint8_t> planned_;
  std::vector<std::uint8_t> visiting_;
  std::vector<int> frustrated_;
  std::vector<std::size_t> order_;
  std::vector<std::int32_t> queue_;
  std::vector<std::int32_t> path_;
  std::vector<int> scratch_;
  std::uint32_t search_epoch_ = 0;
  std::uint32_t step_epoch_ = 0;
  std::size_t last_covered_ = 0;
  int stalled_ = 0;
  std::vector<JointStep> joint_;
  std::size_t joint_next_ = 0;
  std::array<std::size_t, 2> pair_{};
  int joint_cooldown_ = 0;
  int joint_waited_ = 0;
  std::vector<std::uint32_t> joint_seen_;
  std::vector<std::int64_t> joint_parent_;
  std::vector<JointStep> joint_move_;
  std::vector<std::int64_t> joint_queue_;
  std::uint32_t joint_epoch_ = 0;
  std::vector<Option> options_a_;
  std::vector<Option> options_b_;
  std::vector<std::size_t> scratch_robots_;
};

/// @brief The baseline of a name, for the command line: "random" (RandomController), "greedy"
/// (GreedyController) or "plan" (PlanFollower, which needs the next-step option).
/// @param name The name.
/// @return A new controller, or nullptr for any other name.
inline std::unique_ptr<Controller> make_planner(std::string_view name) {
  if (name == "random") return std::make_unique<RandomController>();
  if (name == "greedy") return std::make_unique<GreedyController>();
  if (name == "plan") return std::make_unique<PlanFollower>();
  return nullptr;
}

}  // namespace decpomdp::smorphi
