/// @file imitation.hpp
/// @brief The greedy planner as a privileged teacher of the learned teams: DAgger rounds in
/// the Smorphi world. The planner sees the whole world; each robot's student policy sees
/// only its own observation and mask, and learns the planner's action for it there.
///
/// Round k plays episodes in which, at every step, the teacher acts with probability
/// `0.5^k` and the student (sampled) otherwise, and records every robot's observation,
/// mask and the teacher's action for it; the student is then fitted (train::Imitation) to
/// all rounds' records so far. Round 0 is behaviour cloning of the teacher's own episodes;
/// the later rounds label the states the student itself reaches (Ross et al., 2011).
///
/// The teacher is the greedy planner or, with TeacherKind::plans, the team's own next-step
/// plans (what the team knows; the greedy planner only where a robot has none).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/smorphi/evaluate.hpp"
#include "decpomdp/smorphi/legality.hpp"
#include "decpomdp/smorphi/observation.hpp"
#include "decpomdp/smorphi/planners.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/train/imitation.hpp"

namespace decpomdp::smorphi {

/// @brief Who labels the demonstrations.
enum class TeacherKind : std::uint8_t {
  greedy,  ///< the greedy planner: the whole world known, paths planned for the team
  plans,   ///< PlanTeacher: the team's next-step plans, the greedy planner where a robot has none
};

/// @brief A teacher that knows what the team knows: each robot's next-step plan that gives
/// way (MapReconstruction::planned_action() on the team's reconstructed map and the shared
/// positions and shapes), and the greedy planner's action only for a robot without a plan
/// (no known uncovered cell reachable, where the whole map says where to explore). Its
/// choice is a function of shared knowledge and so easier for a student to read from its
/// own observation history than the planner's team-wide paths on the true map.
///
/// It keeps its own copy of the team's map: reset() on the first step of an episode, update()
/// on every later one, as the world does for the observation it offers.
class PlanTeacher final : public Controller {
 public:
  /// @brief A teacher for worlds observed with @p observed.
  /// @param observed The world's observation settings (window, fixed shapes); the plans
  /// give way and see the others' shapes whatever they say.
  /// @param fallback The greedy planner's settings.
  PlanTeacher(ObservationOptions observed, const GreedyOptions& fallback)
      : options_(std::move(observed)), greedy_(fallback) {
    options_.next_step = options_.share_shapes = options_.give_way = true;
    options_.make_way = false;
    options_.knowledge_mask = false;
  }

  /// @brief The name.
  /// @return "plans".
  [[nodiscard]] std::string name() const override { return "plans"; }
  /// @brief Starts an episode.
  /// @param seed The episode's controller seed (for the greedy planner).
  void reset(std::uint64_t seed) override {
    greedy_.reset(seed);
    started_ = false;
  }
  /// @brief Each robot's planned action, or the greedy planner's.
  /// @param decision The step's inputs.
  /// @param actions Receives the actions.
  void act(const Decision& decision, std::span<int> actions) override {
    greedy_.act(decision, actions);  // every step, so that its memory of the episode stays whole
    const WorldState& s = decision.world;
    if (!team_) team_ = std::make_unique<MapReconstruction>(*s.map, options_);
    if (started_) {
      team_->update(s);
    } else {
      team_->reset(s);
      started_ = true;
    }
    for (std::size_t r = 0; r < actions.size(); ++r) {
      if (const auto planned = team_->planned_action(s, r)) actions[r] = *planned;
    }
  }

 private:
  ObservationOptions options_;
  GreedyController greedy_;
  std::unique_ptr<MapReconstruction> team_;  // the team's map, built on the first step
  bool started_ = false;
};

/// @brief A Controller that lets the teacher or the student act and records the teacher's
/// action for every robot.
class DemonstrationRecorder final : public Controller {
 public:
  /// @brief A recorder.
  /// @param teacher Chooses the labels (and acts when the draw says so).
  /// @param student The student's actors, or null for the teacher alone.
  /// @param teacher_share Chance per step that the teacher's joint action is taken.
  /// @param sink Receives the samples.
  DemonstrationRecorder(Controller& teacher, const ppo::Actors* student, double teacher_share,
                        train::Demonstrations& sink)
      : teacher_(teacher), student_(student), teacher_share_(teacher_share), sink_(sink) {}

  /// @brief The name.
  /// @return "dagger".
  [[nodiscard]] std::string name() const override { return "dagger"; }
  /// @brief Resets the teacher and the draws.
  /// @param seed The episode's controller seed.
  void reset(std::uint64_t seed) override {
    teacher_.reset(seed);
    rng_.reseed(SeedTree{seed}.child(1).seed());
    ppo::Actors::begin_episode(workspace_);
    sink_.start_episode();
  }
  /// @brief Records the teacher's actions, then acts.
  /// @param decision The step's inputs.
  /// @param actions Receives the joint action.
  void act(const Decision& decision, std::span<int> actions) override {
    labels_.resize(actions.size());
    teacher_.act(decision, labels_);
    for (std::size_t r = 0; r < actions.size(); ++r) {
      // The planner sometimes waits with a move it knows fails; where the robot's own mask
      // forbids that move too, there is nothing for the student to learn.
      if (decision.allowed(r)[static_cast<std::size_t>(labels_[r])] != 0) {
        sink_.add(r, decision.observation(r), decision.allowed(r), labels_[r]);
      } else {
        sink_.add_unlabelled(r, decision.observation(r), decision.allowed(r));  // a recurrent student still sees it
        ++unlearnable_;
      }
    }
    if (student_ == nullptr || rng_.uniform01() < teacher_share_) {
      std::copy(labels_.begin(), labels_.end(), actions.begin());
    } else {
      student_->act(decision.observations, decision.mask, actions, rng_, /*greedy=*/false, workspace_);
    }
  }
  /// @brief Teacher actions the robot's own mask forbade (not recorded).
  /// @return The count.
  [[nodiscard]] std::size_t unlearnable() const noexcept { return unlearnable_; }

 private:
  Controller& teacher_;
  const ppo::Actors* student_;
  double teacher_share_;
  train::Demonstrations& sink_;
  std::vector<int> labels_;
  Rng rng_{0};
  ppo::ActWorkspace workspace_;
  std::size_t unlearnable_ = 0;
};

/// @brief What one round of demonstrations gave.
struct DemonstrationRound {
  train::Demonstrations demonstrations;  ///< the samples, episode by episode
  EvaluationSummary episodes;            ///< the episodes played (teacher and student mixed)
  std::size_t unlearnable = 0;           ///< teacher actions the robots' masks forbade
};

/// @brief Plays @p episodes episodes with a DemonstrationRecorder over the teacher,
/// on copies of @p worlds (episode e on world `e % worlds.size()`, seeds
/// episode_seed(seed, e) and controller_seed(seed, e)), spread over the pool's threads;
/// the result does not depend on their number.
/// @tparam Reward The worlds' reward spec.
/// @param worlds The worlds (a generating world draws a map per episode). They may differ in
/// map size and, for a student that serves any team (ppo::Actors::serves_any_team()) on a
/// team-invariant observation, in team size, up to the student's agent count.
/// @param teacher The greedy planner's settings.
/// @param student The student, or null for the teacher alone.
/// @param teacher_share Chance per step that the teacher's joint action is taken.
/// @param episodes How many episodes.
/// @param seed The round's seed.
/// @param pool The threads.
/// @param spaces The student's spaces (the samples' layout).
/// @param kind Who labels: the greedy planner, or the team's plans (PlanTeacher).
/// @return The samples and the episodes.
/// @throws std::invalid_argument for a world whose team the student cannot act for.
template <class Reward>
DemonstrationRound demonstrate(const std::vector<BasicWorld<Reward>>& worlds, const GreedyOptions& teacher,
                               const ppo::Actors* student, double teacher_share, std::size_t episodes,
                               std::uint64_t seed, ThreadPool& pool, const ppo::Spaces& spaces,
                               TeacherKind kind = TeacherKind::greedy) {
  std::vector<train::Demonstrations> samples(episodes, train::Demonstrations(spaces));
  std::vector<EpisodeResult> results(episodes);
  std::vector<std::size_t> unlearnable(episodes, 0);
  for (const auto& world : worlds) {
    if (world.num_agents() > spaces.agents || (world.num_agents() != spaces.agents && student != nullptr &&
                                               !student->serves_any_team())) {
      throw std::invalid_argument("demonstrate: a world of " + std::to_string(world.num_agents()) +
                                  " robots for a student of " + std::to_string(spaces.agents) +
                                  " agents (smaller teams need a student that serves any team)");
    }
  }
  pool.parallel_for(episodes, [&](std::size_t e) {
    BasicWorld<Reward> world = worlds[e % worlds.size()];
    std::unique_ptr<Controller> labeller;
    if (kind == TeacherKind::plans) {
      labeller = std::make_unique<PlanTeacher>(world.observation_model().options(), teacher);
    } else {
      labeller = std::make_unique<GreedyController>(teacher);
    }
    // A smaller team's robots are the student's first agents, acting through the same network.
    std::optional<ppo::Actors> team;
    if (student != nullptr && world.num_agents() != spaces.agents) team = student->for_team(world.num_agents());
    DemonstrationRecorder recorder(*labeller, team ? &*team : student, teacher_share, samples[e]);
    results[e] = run_episode(world, recorder, episode_seed(seed, e), controller_seed(seed, e));
    unlearnable[e] = recorder.unlearnable();
  });
  DemonstrationRound round{train::Demonstrations(spaces), summarise(std::move(results)), 0};
  for (std::size_t e = 0; e < episodes; ++e) {
    round.demonstrations.append(samples[e]);
    round.unlearnable += unlearnable[e];
  }
  return round;
}

/// @brief Settings of a DAgger run.
struct DaggerOptions {
  std::size_t rounds = 4;                ///< rounds (round k: the teacher acts with chance 0.5^k)
  std::size_t episodes = 32;             ///< episodes per round
  train::ImitationConfig fit;            ///< behaviour cloning after each round
  /// Each epoch of a fit passes over this many rounds' worth of samples (the newest round's
  /// count times replay), drawn at random from all rounds, so that a round costs the same
  /// however many came before; 0: every sample, each epoch (the cost then grows with the
  /// rounds, the whole run with their square). Overrides fit.epoch_samples.
  std::size_t replay = 0;
  GreedyOptions teacher;                 ///< the greedy planner's settings
  TeacherKind teacher_kind = TeacherKind::greedy;  ///< who labels
  /// Weight of the samples the teacher labels with a reconfiguration (the moves weigh 1):
  /// they are a few in a hundred labels, and a team that misses one at a slit or a shaft
  /// stays in its room. Overrides fit.label_weights unless 1.
  double reconfigure_weight = 1.0;
  /// @brief How the rounds use several worlds.
  enum class Schedule : std::uint8_t {
    interleaved,  ///< every round plays episode e on world `e % worlds.size()`
    stages,       ///< the worlds in turn, an equal share of the rounds each (round k on world
                  ///< `k * worlds.size() / rounds`): a curriculum when they grow
  };
  /// How the rounds use several worlds (the samples of every round stay in the fits either way).
  Schedule schedule = Schedule::interleaved;
};

/// @brief One round's report.
struct DaggerReport {
  std::size_t round = 0;          ///< 0, 1, ...
  double teacher_share = 1.0;     ///< chance per step that the teacher acted
  std::size_t samples = 0;        ///< samples fitted so far (all rounds)
  std::size_t unlearnable = 0;    ///< this round's teacher actions the masks forbade
  double success_rate = 0.0;      ///< this round's episodes at full coverage (0 to 1)
  double mean_steps = 0.0;        ///< their mean length
  train::ImitationReport fit;     ///< the fit after the round
};

/// @brief Trains @p student by DAgger from the teacher of @p options.
/// @tparam Reward The worlds' reward spec.
/// @param worlds The worlds the episodes are played in.
/// @param student The actors (updated).
/// @param options The settings.
/// @param seed The run's seed (rounds and fits draw from its children).
/// @param pool The threads for the episodes.
/// @param on_round Called after every round (may be empty).
template <class Reward>
void dagger(const std::vector<BasicWorld<Reward>>& worlds, ppo::Actors& student, const DaggerOptions& options,
            std::uint64_t seed, ThreadPool& pool, const std::function<void(const DaggerReport&)>& on_round = {}) {
  const SeedTree root{seed};
  train::Imitation imitation(student);
  train::Demonstrations all(student.spaces());
  Rng fit_rng = root.child(0).rng();
  for (std::size_t k = 0; k < options.rounds; ++k) {
    DaggerReport report;
    report.round = k;
    report.teacher_share = std::ldexp(1.0, -static_cast<int>(k));
    std::vector<BasicWorld<Reward>> stage;
    if (options.schedule == DaggerOptions::Schedule::stages) stage = {worlds[k * worlds.size() / options.rounds]};
    DemonstrationRound round = demonstrate(stage.empty() ? worlds : stage, options.teacher, k == 0 ? nullptr : &student,
                                           report.teacher_share, options.episodes, root.child(k + 1).seed(), pool,
                                           student.spaces(), options.teacher_kind);
    all.append(round.demonstrations);
    report.samples = all.labelled();
    report.unlearnable = round.unlearnable;
    report.success_rate = round.episodes.success_rate;
    report.mean_steps = round.episodes.mean_steps;
    train::ImitationConfig fit = options.fit;
    if (options.replay > 0) fit.epoch_samples = options.replay * round.demonstrations.labelled();
    if (options.reconfigure_weight != 1.0) {
      fit.label_weights.assign(student.spaces().action_width, options.reconfigure_weight);
      std::fill_n(fit.label_weights.begin(), move_offsets.size(), 1.0);  // the first actions move
    }
    report.fit = imitation.fit(student, all, fit, fit_rng);
    if (on_round) on_round(report);
  }
}

}  // namespace decpomdp::smorphi
