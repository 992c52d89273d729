/// @file dynamics.hpp
/// @brief The rules of the Smorphi coverage world (spec sections 3-6): the world state, the
/// simultaneous joint step with illegal-move and conflict resolution, the dynamic obstacles
/// and coverage. Models decpomdp::Dynamics for the Robot agent.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/compose.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/types.hpp"
#include "decpomdp/smorphi/generator.hpp"
#include "decpomdp/smorphi/legality.hpp"
#include "decpomdp/smorphi/map_data.hpp"
#include "decpomdp/smorphi/robot.hpp"

namespace decpomdp::smorphi {

/// @brief Most robots one world may hold (conflicts are tracked in 64-bit sets).
inline constexpr std::size_t max_robots = 64;

/// @brief Occupancy code of a cell that holds a dynamic obstacle.
inline constexpr std::uint8_t dynamic_mark = 255;

/// @brief Everything that changes during an episode.
///
/// Cells are row-major indices (`y * width + x`). `occupancy` holds 0 for an empty cell,
/// `r + 1` for a module of robot `r`, and dynamic_mark for a dynamic obstacle.
struct WorldState {
  const MapData* map = nullptr;         ///< the episode's static map (owned by the dynamics or by episode_map)
  std::shared_ptr<const MapData> episode_map;  ///< the map drawn for this episode in generated-map mode, else empty
  std::vector<Pose> poses;              ///< one per robot
  std::vector<std::int32_t> cells;      ///< robot r's module k is on `cells[r * modules + k]`
  std::vector<std::int32_t> dynamic;    ///< one cell per dynamic obstacle
  std::vector<std::uint8_t> occupancy;  ///< per cell: 0, robot + 1 or dynamic_mark
  std::vector<std::uint8_t> covered;    ///< per cell: 1 once a module has stood on it
  std::size_t covered_count = 0;        ///< covered coverable cells
  int t = 0;                            ///< steps taken this episode
  int max_steps = 0;                    ///< t_s: the step that truncates the episode
  std::uint64_t illegal_moves = 0;      ///< rejected actions this episode (all robots)
  std::uint64_t reconfigurations = 0;   ///< accepted reconfigurations this episode
  /// @brief The episode's metrics so far: coverage (%), illegal_moves, reconfigurations, steps.
  std::array<Metric, 4> metrics = {Metric{"coverage", 0.0}, Metric{"illegal_moves", 0.0},
                                   Metric{"reconfigurations", 0.0}, Metric{"steps", 0.0}};

  /// @brief Number of robots.
  /// @return The count.
  [[nodiscard]] std::size_t robots() const noexcept { return poses.size(); }
  /// @brief The module cells of one robot.
  /// @param r Robot index.
  /// @return Its cells, in module order.
  [[nodiscard]] std::span<const std::int32_t> robot_cells(std::size_t r) const noexcept {
    const std::size_t m = map->modules();
    return std::span<const std::int32_t>(cells).subspan(r * m, m);
  }
  /// @brief Coverage in percent of the coverable cells.
  /// @return 0 to 100.
  [[nodiscard]] double coverage() const noexcept {
    return 100.0 * static_cast<double>(covered_count) / static_cast<double>(map->coverable_count());
  }
  /// @brief Whether every coverable cell is covered.
  /// @return true at full coverage.
  [[nodiscard]] bool complete() const noexcept { return covered_count == map->coverable_count(); }
};

/// @brief What happened to one robot in a step (read by the reward terms).
struct RobotEvents {
  bool legal = true;                 ///< its proposal was accepted
  bool reconfigured = false;         ///< it took a transition
  std::uint8_t entered_uncovered = 0;  ///< modules that moved onto a cell uncovered before the step, not narrow
  std::uint8_t entered_narrow = 0;     ///< modules that moved onto a narrow cell uncovered before the step
  std::uint8_t entered_covered = 0;    ///< modules that moved onto a cell covered before the step
  bool near_dynamic = false;         ///< after the step a dynamic obstacle is at Chebyshev distance 1 of its footprint
};

/// @brief What a step's resolution recorded.
struct StepEvents {
  std::vector<RobotEvents> robots;    ///< one per robot
  std::size_t covered_before = 0;     ///< covered coverable cells before the step
  std::size_t covered_after = 0;      ///< and after it
  std::size_t coverable = 0;          ///< coverable cells of the map
  int t = 0;                          ///< this step's number (the first step is 1)
  bool completed = false;             ///< coverage reached 100 % in this step
  bool truncated = false;             ///< t reached t_s without full coverage
  /// @brief Scratch of the resolution: each robot's proposed cells (its own cells when the
  /// proposal failed the first check), robot-major.
  std::vector<std::int32_t> proposed_cells;
};

/// @brief Fixed start positions (for hand-built scenarios and experiments): every robot's
/// pose and every dynamic obstacle's cell. Robots must be on legal placements of the start
/// component, nothing may overlap.
struct StartState {
  std::vector<Pose> robots;   ///< one per robot
  std::vector<Cell> dynamic;  ///< the dynamic obstacles (their count replaces the configured one)
};

/// @brief Settings of the rules.
struct DynamicsOptions {
  std::size_t dynamic_obstacles = 0;   ///< K (in generated-map mode only if dynamic_per_map is false)
  int max_steps = 1000;                ///< t_s
  bool oracle_mask = false;            ///< offer the oracle mask: the first check on the true state (an ablation)
  std::optional<StartState> start;     ///< fixed start instead of the random placement
  /// @brief If set, every episode is on a fresh map from generate_map() (this size and kind,
  /// the seed drawn from the episode's generator) instead of the dynamics' map.
  std::optional<GeneratorOptions> generate;
  bool dynamic_per_map = false;        ///< in generated-map mode: K = default_dynamic_obstacles() of each map
};

/// @brief The spec's default number of dynamic obstacles.
/// @param free_cells Free cells of the map.
/// @return `max(1, round(free_cells / 60))`, halves rounded up.
[[nodiscard]] inline std::size_t default_dynamic_obstacles(std::size_t free_cells) noexcept {
  const auto k = static_cast<std::size_t>(std::lround(static_cast<double>(free_cells) / 60.0));
  return k < 1 ? 1 : k;
}

/// @brief The true world as one robot meets it (models MapView): the view of the rules'
/// first check (spec section 3). A placement fits where its cells are on the map, free of
/// static and dynamic obstacles; a workspace is clear where its cells are on the map, free
/// of static obstacles and of everything that occupies a cell but the robot itself.
struct WorldView {
  const WorldState* state;  ///< the world before the step
  std::size_t robot;        ///< the robot that acts
  /// @brief Whether a placement fits.
  /// @param shape Shape index.
  /// @param anchor Any cell.
  /// @return true if it fits.
  [[nodiscard]] bool fits(std::size_t shape, Cell anchor) const noexcept {
    const MapData& map = *state->map;
    if (!map.placement_legal(shape, anchor)) return false;
    const auto base = static_cast<std::int32_t>(map.grid().index(anchor));
    const std::int32_t* deltas = map.footprint_deltas(shape);
    for (std::size_t k = 0; k < map.modules(); ++k) {
      if (state->occupancy[static_cast<std::size_t>(base + deltas[k])] == dynamic_mark) return false;
    }
    return true;
  }
  /// @brief Whether a transition's workspace is clear.
  /// @param transition Transition index.
  /// @param anchor The robot's anchor.
  /// @return true if clear.
  [[nodiscard]] bool clear(std::size_t transition, Cell anchor) const noexcept {
    const MapData& map = *state->map;
    if (!map.workspace_free(transition, anchor)) return false;
    const auto origin = static_cast<std::int32_t>(map.grid().index(anchor));
    const auto own = static_cast<std::uint8_t>(robot + 1);
    for (std::int32_t d : map.workspace_deltas(transition)) {
      const std::uint8_t occ = state->occupancy[static_cast<std::size_t>(origin + d)];
      if (occ != 0 && occ != own) return false;
    }
    return true;
  }
};

/// @brief The first check of a proposal (spec section 3): step_allowed() in the WorldView.
/// @param state The world before the step.
/// @param robot The proposing robot.
/// @param proposal Its proposal.
/// @param cells Receives the proposed cells (module order) when the check passes.
/// @return true if the proposal passes.
inline bool passes_first_check(const WorldState& state, std::size_t robot, const Proposal& proposal,
                               std::span<std::int32_t> cells) noexcept {
  if (proposal.kind == Proposal::Kind::unavailable) return false;
  const MapData& map = *state.map;
  const bool reconfigures = proposal.kind == Proposal::Kind::reconfigure;
  const Step step{reconfigures ? first_reconfiguration : 0, proposal.to.shape, proposal.to.anchor, proposal.transition};
  if (!step_allowed(WorldView{&state, robot}, state.poses[robot].anchor, step)) return false;
  const auto base = static_cast<std::int32_t>(map.grid().index(step.anchor));
  const std::int32_t* deltas = map.footprint_deltas(step.shape);
  for (std::size_t k = 0; k < map.modules(); ++k) cells[k] = base + deltas[k];
  return true;
}

/// @brief The rules of the world: reset places robots and dynamic obstacles, apply resolves
/// a joint step, outcome says when the episode ends.
class CoverageDynamics {
 public:
  using state_type = WorldState;   ///< the world state
  using events_type = StepEvents;  ///< what a step records

  /// @brief Rules on a map.
  /// @param map The analysed map (shared, immutable).
  /// @param options The settings.
  /// @param robots The number of robots (at most max_robots).
  CoverageDynamics(std::shared_ptr<const MapData> map, DynamicsOptions options, std::size_t robots)
      : map_(std::move(map)), options_(std::move(options)), robots_(robots) {
    if (!map_) throw std::invalid_argument("CoverageDynamics: no map data");
    if (robots_ == 0 || robots_ > max_robots) {
      throw std::invalid_argument("CoverageDynamics: the robot count must be in 1.." + std::to_string(max_robots));
    }
    if (map_->coverable_count() <= robots_ * map_->modules()) {
      throw std::invalid_argument("CoverageDynamics: the map has " + std::to_string(map_->coverable_count()) +
                                  " coverable cells, not more than the " + std::to_string(robots_ * map_->modules()) +
                                  " cells the robots stand on");
    }
    if (options_.max_steps < 1) throw std::invalid_argument("CoverageDynamics: max_steps must be at least 1");
    if (options_.start) {
      validate_start(*options_.start);
      options_.dynamic_obstacles = options_.start->dynamic.size();
    }
    if (options_.dynamic_obstacles + robots_ * map_->modules() > map_->free_count()) {
      throw std::invalid_argument("CoverageDynamics: " + std::to_string(options_.dynamic_obstacles) +
                                  " dynamic obstacles and " + std::to_string(robots_) + " robots do not fit on " +
                                  std::to_string(map_->free_count()) + " free cells");
    }
  }

  /// @brief The map data.
  /// @return The shared map.
  [[nodiscard]] const std::shared_ptr<const MapData>& map() const noexcept { return map_; }
  /// @brief The settings.
  /// @return The options.
  [[nodiscard]] const DynamicsOptions& options() const noexcept { return options_; }
  /// @brief Number of robots.
  /// @return The count.
  [[nodiscard]] std::size_t robots() const noexcept { return robots_; }

  /// @brief Starts an episode: robots at random placements of the start component (each
  /// overlapping no robot placed before; a fixed robot in its shape), then the dynamic
  /// obstacles on random free cells that nothing occupies (spec sections 4 and 5).
  /// @param state Receives the new world.
  /// @param agents The robots (their fixed shapes matter).
  /// @param rng The episode's generator.
  void reset(WorldState& state, std::span<const Robot> agents, Rng& rng) const {
    std::size_t dynamic_obstacles = options_.dynamic_obstacles;
    if (options_.generate) {
      state.episode_map = draw_map(rng);
      state.map = state.episode_map.get();
      if (options_.dynamic_per_map) dynamic_obstacles = default_dynamic_obstacles(state.map->free_count());
    } else {
      state.episode_map.reset();
      state.map = map_.get();
    }
    const MapData& map = *state.map;
    const std::size_t m = map.modules();
    state.poses.resize(robots_);
    state.cells.resize(robots_ * m);
    state.dynamic.resize(dynamic_obstacles);
    state.occupancy.assign(map.cells(), 0);
    state.covered.assign(map.cells(), 0);
    state.covered_count = 0;
    state.t = 0;
    state.max_steps = options_.max_steps;
    state.illegal_moves = 0;
    state.reconfigurations = 0;
    if (options_.start) {
      for (std::size_t r = 0; r < robots_; ++r) stamp_robot(state, r, options_.start->robots[r]);
      for (std::size_t k = 0; k < state.dynamic.size(); ++k) {
        const auto c = static_cast<std::int32_t>(map.grid().index(options_.start->dynamic[k]));
        state.dynamic[k] = c;
        state.occupancy[static_cast<std::size_t>(c)] = dynamic_mark;
      }
    } else {
      place_robots(state, agents, rng);
      for (std::int32_t& c : state.dynamic) {
        c = random_empty_cell(state, rng);
        state.occupancy[static_cast<std::size_t>(c)] = dynamic_mark;
      }
    }
    for (std::size_t i = 0; i < state.cells.size(); ++i) {
      const auto c = static_cast<std::size_t>(state.cells[i]);
      if (state.covered[c] == 0) {
        state.covered[c] = 1;
        state.covered_count += map.coverable(c) ? 1 : 0;
      }
    }
    update_metrics(state);
  }

  /// @brief A robot's pose.
  /// @param state The world.
  /// @param robot Robot index.
  /// @return Its pose.
  [[nodiscard]] const Pose& agent_state(const WorldState& state, std::size_t robot) const noexcept {
    return state.poses[robot];
  }

  /// @brief One joint step (spec section 3): the first check of every proposal, then rounds
  /// of simultaneous conflict rejections until nothing changes; the accepted robots move,
  /// coverage grows, then each dynamic obstacle moves in turn (section 4).
  /// @param state The world; moved on by one step.
  /// @param agents The robots.
  /// @param proposals One proposal per robot.
  /// @param events Receives what happened.
  /// @param rng The episode's generator (the dynamic obstacles draw from it).
  void apply(WorldState& state, std::span<const Robot> agents, std::span<const Proposal> proposals,
             StepEvents& events, Rng& rng) const {
    (void)agents;  // proposals already say what each robot can do
    if (state.complete() || state.t >= state.max_steps) {
      throw std::logic_error("smorphi: step after the end of the episode (call reset first)");
    }
    const MapData& map = *state.map;
    const std::size_t n = robots_;
    const std::size_t m = map.modules();
    events.robots.assign(n, RobotEvents{});
    events.proposed_cells.resize(n * m);
    events.covered_before = state.covered_count;
    events.coverable = map.coverable_count();
    ++state.t;
    events.t = state.t;

    const std::uint64_t accepted = resolve(state, proposals, events);

    // Vacate every accepted robot's old cells first, so a robot may follow another.
    for (std::size_t r = 0; r < n; ++r) {
      if ((accepted >> r & 1U) == 0) continue;
      for (std::size_t k = 0; k < m; ++k) state.occupancy[static_cast<std::size_t>(state.cells[r * m + k])] = 0;
    }
    for (std::size_t r = 0; r < n; ++r) {
      RobotEvents& ev = events.robots[r];
      if ((accepted >> r & 1U) == 0) {
        ev.legal = false;
        ++state.illegal_moves;
        continue;
      }
      ev.legal = true;
      ev.reconfigured = proposals[r].kind == Proposal::Kind::reconfigure;
      state.reconfigurations += ev.reconfigured ? 1 : 0;
      state.poses[r] = proposals[r].to;
      for (std::size_t k = 0; k < m; ++k) {
        const std::int32_t to = events.proposed_cells[r * m + k];
        const auto cell = static_cast<std::size_t>(to);
        state.occupancy[cell] = static_cast<std::uint8_t>(r + 1);
        if (state.cells[r * m + k] == to) continue;
        state.cells[r * m + k] = to;
        if (state.covered[cell] != 0) {
          ++ev.entered_covered;
        } else {
          if (map.narrow(cell)) {
            ++ev.entered_narrow;
          } else {
            ++ev.entered_uncovered;
          }
          state.covered[cell] = 1;
          state.covered_count += map.coverable(cell) ? 1 : 0;
        }
      }
    }

    move_dynamic_obstacles(state, rng);
    mark_vicinity(state, events);

    events.covered_after = state.covered_count;
    events.completed = state.complete();
    events.truncated = !events.completed && state.t >= state.max_steps;
    update_metrics(state);
  }

  /// @brief Whether the episode ended: terminated at full coverage, truncated at t_s.
  /// @param state The world.
  /// @return The outcome.
  [[nodiscard]] StepOutcome outcome(const WorldState& state) const noexcept {
    const bool done = state.complete();
    return {done, !done && state.t >= state.max_steps};
  }

  /// @brief The episode's metrics: coverage (%), illegal_moves, reconfigurations, steps.
  /// @param state The world.
  /// @return A view of the state's metrics.
  [[nodiscard]] std::span<const Metric> metrics(const WorldState& state) const noexcept { return state.metrics; }

  /// @brief With the oracle mask on, clears the actions that would fail the first check now
  /// (and the ones the robot never has). That reads the true state, which no robot knows:
  /// it is an ablation; the knowledge mask is MapReconstruction's. If that leaves nothing,
  /// every action is allowed again: the robot stays whatever it picks. With the option off
  /// the mask stays all ones.
  /// @param state The world.
  /// @param agents The robots.
  /// @param robot The robot.
  /// @param mask Its flags (all 1 on entry).
  void action_mask(const WorldState& state, std::span<const Robot> agents, std::size_t robot,
                   std::span<std::uint8_t> mask) const {
    if (!options_.oracle_mask) return;
    const Robot& agent = agents[robot];
    agent.clear_unavailable(state.poses[robot], mask);
    std::array<std::int32_t, max_modules> cells{};
    bool any = false;
    for (std::size_t a = 0; a < mask.size(); ++a) {
      if (mask[a] == 0) continue;
      const Proposal p = agent.propose(state.poses[robot], static_cast<int>(a));
      mask[a] = passes_first_check(state, robot, p, cells) ? 1 : 0;
      any = any || mask[a] != 0;
    }
    if (!any) std::fill(mask.begin(), mask.end(), std::uint8_t{1});
  }

 private:
  // A fresh map for generated-map mode: seeds from the episode's generator with the top bit
  // set, so they never meet the small seeds of the shipped and evaluation maps; a seed whose
  // layouts all fail is replaced by the next draw.
  std::shared_ptr<const MapData> draw_map(Rng& rng) const {
    GeneratorOptions g = *options_.generate;
    constexpr int seeds = 16;
    for (int tries = 0; tries < seeds; ++tries) {
      g.seed = rng() | (std::uint64_t{1} << 63);
      try {
        auto map = std::make_shared<const MapData>(generate_map(g), map_->shapes());
        if (map->coverable_count() > robots_ * map->modules()) return map;
      } catch (const std::runtime_error&) {
        // no layout qualified for this seed: draw another
      }
    }
    throw std::runtime_error("smorphi: no generated " + std::to_string(g.size) + "x" + std::to_string(g.size) +
                             " map for " + std::to_string(robots_) + " robots in " + std::to_string(seeds) + " seeds");
  }

  // The spec's resolution; returns the set of accepted robots and leaves each robot's
  // proposed cells in events.proposed_cells.
  std::uint64_t resolve(const WorldState& state, std::span<const Proposal> proposals, StepEvents& events) const {
    const MapData& map = *state.map;
    const std::size_t n = robots_;
    const std::size_t m = map.modules();
    const std::uint64_t everyone = n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
    std::uint64_t accepted = 0;
    std::uint64_t reconfiguring = 0;
    for (std::size_t r = 0; r < n; ++r) {
      auto cells = std::span<std::int32_t>(events.proposed_cells).subspan(r * m, m);
      if (passes_first_check(state, r, proposals[r], cells)) {
        accepted |= std::uint64_t{1} << r;
        if (proposals[r].kind == Proposal::Kind::reconfigure) reconfiguring |= std::uint64_t{1} << r;
      } else {
        std::copy_n(state.cells.begin() + static_cast<std::ptrdiff_t>(r * m), m, cells.begin());
      }
    }
    if (accepted == 0) return 0;
    // Who blocks whom: overlap[r] = accepted robots whose proposals overlap r's; on_old[r] =
    // robots whose current cells r's proposal covers (they block r if they stay); on_space[r]
    // = robots whose proposals lie in r's workspace.
    std::array<std::uint64_t, max_robots> overlap{};
    std::array<std::uint64_t, max_robots> on_old{};
    std::array<std::uint64_t, max_robots> on_space{};
    const std::int32_t* proposed = events.proposed_cells.data();
    for (std::size_t r = 0; r < n; ++r) {
      if ((accepted >> r & 1U) == 0) continue;
      for (std::size_t k = 0; k < m; ++k) {
        const std::uint8_t occ = state.occupancy[static_cast<std::size_t>(proposed[r * m + k])];
        if (occ != 0 && occ != dynamic_mark && occ != r + 1) on_old[r] |= std::uint64_t{1} << (occ - 1);
      }
      for (std::size_t q = r + 1; q < n; ++q) {
        if ((accepted >> q & 1U) == 0) continue;
        if (cells_meet(proposed + r * m, m, proposed + q * m, m)) {
          overlap[r] |= std::uint64_t{1} << q;
          overlap[q] |= std::uint64_t{1} << r;
        }
      }
    }
    for (std::size_t r = 0; r < n; ++r) {
      if ((reconfiguring >> r & 1U) == 0) continue;
      const auto origin = static_cast<std::int32_t>(map.grid().index(state.poses[r].anchor));
      const auto& ws = map.workspace_deltas(proposals[r].transition);
      for (std::size_t q = 0; q < n; ++q) {
        if (q == r || (accepted >> q & 1U) == 0) continue;
        for (std::int32_t d : ws) {
          if (std::find(proposed + q * m, proposed + q * m + m, origin + d) != proposed + q * m + m) {
            on_space[r] |= std::uint64_t{1} << q;
            break;
          }
        }
      }
    }
    for (;;) {
      std::uint64_t rejected = 0;
      const std::uint64_t stays = everyone & ~accepted;
      for (std::size_t r = 0; r < n; ++r) {
        if ((accepted >> r & 1U) == 0) continue;
        if ((overlap[r] & accepted) != 0 || (on_old[r] & stays) != 0 || (on_space[r] & accepted) != 0) {
          rejected |= std::uint64_t{1} << r;
        }
      }
      if (rejected == 0) break;
      accepted &= ~rejected;
      for (std::size_t r = 0; r < n; ++r) {
        if ((rejected >> r & 1U) != 0) {
          std::copy_n(state.cells.begin() + static_cast<std::ptrdiff_t>(r * m), m,
                      events.proposed_cells.begin() + static_cast<std::ptrdiff_t>(r * m));
        }
      }
    }
    return accepted;
  }

  static bool cells_meet(const std::int32_t* a, std::size_t na, const std::int32_t* b, std::size_t nb) noexcept {
    for (std::size_t i = 0; i < na; ++i) {
      for (std::size_t j = 0; j < nb; ++j) {
        if (a[i] == b[j]) return true;
      }
    }
    return false;
  }

  // Each obstacle in turn picks stay/up/down/left/right; a pick onto a static obstacle, a
  // robot or another obstacle means it stays; a pick off the map makes it reappear on a
  // random free cell that nothing occupies.
  void move_dynamic_obstacles(WorldState& state, Rng& rng) const {
    const Grid& grid = state.map->grid();
    for (std::int32_t& cell : state.dynamic) {
      const auto pick = rng.uniform_int(5);
      if (pick == 0) continue;
      const Cell to = grid.cell(static_cast<std::size_t>(cell)) + move_offsets[pick - 1];
      if (!grid.in_bounds(to)) {
        state.occupancy[static_cast<std::size_t>(cell)] = 0;
        cell = random_empty_cell(state, rng);
        state.occupancy[static_cast<std::size_t>(cell)] = dynamic_mark;
        continue;
      }
      const std::size_t i = grid.index(to);
      if (grid.blocked(i) || state.occupancy[i] != 0) continue;
      state.occupancy[static_cast<std::size_t>(cell)] = 0;
      cell = static_cast<std::int32_t>(i);
      state.occupancy[i] = dynamic_mark;
    }
  }

  void mark_vicinity(const WorldState& state, StepEvents& events) const {
    const Grid& grid = state.map->grid();
    for (const std::int32_t cell : state.dynamic) {
      const Cell c = grid.cell(static_cast<std::size_t>(cell));
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Cell nb{c.x + dx, c.y + dy};
          if ((dx == 0 && dy == 0) || !grid.in_bounds(nb)) continue;
          const std::uint8_t occ = state.occupancy[grid.index(nb)];
          if (occ != 0 && occ != dynamic_mark) events.robots[occ - 1U].near_dynamic = true;
        }
      }
    }
  }

  // A uniformly random free cell that no robot and no dynamic obstacle occupies (rejection
  // sampling over the free cells; the caller guarantees one exists).
  std::int32_t random_empty_cell(const WorldState& state, Rng& rng) const {
    const auto& free = state.map->free_cells();
    for (;;) {
      const std::int32_t c = free[static_cast<std::size_t>(rng.uniform_int(free.size()))];
      if (state.occupancy[static_cast<std::size_t>(c)] == 0) return c;
    }
  }

  void stamp_robot(WorldState& state, std::size_t r, const Pose& pose) const {
    const MapData& map = *state.map;
    const std::size_t m = map.modules();
    state.poses[r] = pose;
    const auto base = static_cast<std::int32_t>(map.grid().index(pose.anchor));
    const std::int32_t* deltas = map.footprint_deltas(pose.shape);
    for (std::size_t k = 0; k < m; ++k) {
      state.cells[r * m + k] = base + deltas[k];
      state.occupancy[static_cast<std::size_t>(base + deltas[k])] = static_cast<std::uint8_t>(r + 1);
    }
  }

  bool placement_free(const WorldState& state, std::int32_t id) const noexcept {
    const MapData& map = *state.map;
    const auto n = static_cast<std::int32_t>(map.cells());
    const std::int32_t* deltas = map.footprint_deltas(static_cast<std::size_t>(id / n));
    for (std::size_t k = 0; k < map.modules(); ++k) {
      if (state.occupancy[static_cast<std::size_t>(id % n + deltas[k])] != 0) return false;
    }
    return true;
  }

  // Uniform over the placements that overlap no robot placed before: rejection sampling,
  // then (if that keeps failing) a uniform draw among the free placements listed; when a
  // robot finds no room at all, the whole placement starts again.
  void place_robots(WorldState& state, std::span<const Robot> agents, Rng& rng) const {
    const MapData& map = *state.map;
    const auto n = static_cast<std::int32_t>(map.cells());
    for (int attempt = 0; attempt < 64; ++attempt) {
      std::fill(state.occupancy.begin(), state.occupancy.end(), std::uint8_t{0});
      bool placed_all = true;
      for (std::size_t r = 0; r < robots_ && placed_all; ++r) {
        const auto fixed = r < agents.size() ? agents[r].fixed_shape() : std::nullopt;
        const auto& candidates = fixed ? map.start_placements(*fixed) : map.start_placements();
        std::int32_t chosen = -1;
        for (int k = 0; k < 32 && chosen < 0; ++k) {
          const std::int32_t id = candidates[static_cast<std::size_t>(rng.uniform_int(candidates.size()))];
          if (placement_free(state, id)) chosen = id;
        }
        if (chosen < 0) {
          std::size_t count = 0;
          for (std::int32_t id : candidates) count += placement_free(state, id) ? 1 : 0;
          if (count == 0) {
            placed_all = false;
            break;
          }
          auto pick = rng.uniform_int(count);
          for (std::int32_t id : candidates) {
            if (placement_free(state, id) && pick-- == 0) {
              chosen = id;
              break;
            }
          }
        }
        stamp_robot(state, r, Pose{map.grid().cell(static_cast<std::size_t>(chosen % n)), static_cast<std::size_t>(chosen / n)});
      }
      if (placed_all) return;
    }
    throw std::runtime_error("smorphi: cannot place " + std::to_string(robots_) + " robots without overlap on this map");
  }

  void validate_start(const StartState& start) const {
    const MapData& map = *map_;
    if (start.robots.size() != robots_) {
      throw std::invalid_argument("StartState: " + std::to_string(start.robots.size()) + " robot poses for " +
                                  std::to_string(robots_) + " robots");
    }
    std::vector<std::uint8_t> used(map.cells(), 0);
    for (std::size_t r = 0; r < robots_; ++r) {
      const Pose& p = start.robots[r];
      const std::string who = "StartState: robot " + std::to_string(r) + " at (" + std::to_string(p.anchor.x) + ", " +
                              std::to_string(p.anchor.y) + ")";
      if (p.shape >= map.shapes().size() || !map.placement_legal(p.shape, p.anchor)) {
        throw std::invalid_argument(who + " is not a legal placement");
      }
      if (!map.in_start_component(map.placement(p.shape, p.anchor))) {
        throw std::invalid_argument(who + " is outside the start component");
      }
      const auto base = static_cast<std::int32_t>(map.grid().index(p.anchor));
      for (std::size_t k = 0; k < map.modules(); ++k) {
        const auto c = static_cast<std::size_t>(base + map.footprint_deltas(p.shape)[k]);
        if (used[c] != 0) throw std::invalid_argument(who + " overlaps another robot");
        used[c] = 1;
      }
    }
    for (const Cell c : start.dynamic) {
      if (!map.grid().free(c) || used[map.grid().index(c)] != 0) {
        throw std::invalid_argument("StartState: dynamic obstacle at (" + std::to_string(c.x) + ", " +
                                    std::to_string(c.y) + ") is not on a free, empty cell");
      }
      used[map.grid().index(c)] = 1;
    }
  }

  static void update_metrics(WorldState& state) noexcept {
    state.metrics[0].value = state.coverage();
    state.metrics[1].value = static_cast<double>(state.illegal_moves);
    state.metrics[2].value = static_cast<double>(state.reconfigurations);
    state.metrics[3].value = static_cast<double>(state.t);
  }

  std::shared_ptr<const MapData> map_;
  DynamicsOptions options_;
  std::size_t robots_;
};

static_assert(decpomdp::Dynamics<CoverageDynamics, Robot>);

}  // namespace decpomdp::smorphi
