/// @file evaluate.hpp
/// @brief Runs episodes of a Smorphi world with a Controller and summarises them; observers
/// (the trace writer, the terminal view) watch each episode.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "decpomdp/random.hpp"
#include "decpomdp/smorphi/controller.hpp"
#include "decpomdp/smorphi/world.hpp"

namespace decpomdp::smorphi {

/// @brief The summary of one episode.
struct EpisodeResult {
  std::uint64_t seed = 0;              ///< the world's reset seed
  int steps = 0;                       ///< steps taken
  double coverage = 0.0;               ///< final coverage (%)
  double total_return = 0.0;           ///< sum over steps and robots of the rewards
  bool terminated = false;             ///< reached full coverage
  bool truncated = false;              ///< stopped at t_s
  std::uint64_t illegal_moves = 0;     ///< rejected actions (all robots)
  std::uint64_t reconfigurations = 0;  ///< accepted reconfigurations
};

/// @brief Watches an episode as it is played.
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  /// @brief After the reset.
  /// @param world The world's state.
  /// @param seed The reset seed.
  virtual void on_reset(const WorldState& world, std::uint64_t seed) = 0;
  /// @brief After each step.
  /// @param world The world's state after the step.
  /// @param actions The joint action.
  /// @param events What the step recorded.
  /// @param rewards Each robot's reward.
  virtual void on_step(const WorldState& world, std::span<const int> actions, const StepEvents& events,
                       std::span<const float> rewards) = 0;
  /// @brief After the last step.
  /// @param result The episode's summary.
  virtual void on_end(const EpisodeResult& result) = 0;
};

/// @brief The summary of several episodes.
struct EvaluationSummary {
  std::vector<EpisodeResult> episodes;  ///< one per episode, in order
  double mean_coverage = 0.0;           ///< mean final coverage (%)
  double mean_steps = 0.0;              ///< mean episode length (all episodes)
  double mean_return = 0.0;             ///< mean total return
  double success_rate = 0.0;            ///< share of episodes that reached full coverage (0 to 1)
  double mean_reconfigurations = 0.0;   ///< mean accepted reconfigurations per episode (all robots)
};

/// @brief The means of a list of episodes.
/// @param episodes The episodes (kept in the summary).
/// @return The summary (all means 0 for no episode).
[[nodiscard]] inline EvaluationSummary summarise(std::vector<EpisodeResult> episodes) {
  EvaluationSummary summary;
  summary.episodes = std::move(episodes);
  for (const EpisodeResult& r : summary.episodes) {
    summary.mean_coverage += r.coverage;
    summary.mean_steps += r.steps;
    summary.mean_return += r.total_return;
    summary.success_rate += r.terminated ? 1.0 : 0.0;
    summary.mean_reconfigurations += static_cast<double>(r.reconfigurations);
  }
  if (!summary.episodes.empty()) {
    const auto k = static_cast<double>(summary.episodes.size());
    summary.mean_coverage /= k;
    summary.mean_steps /= k;
    summary.mean_return /= k;
    summary.success_rate /= k;
    summary.mean_reconfigurations /= k;
  }
  return summary;
}

/// @brief The world's reset seed of an evaluation episode.
/// @param seed The evaluation's seed.
/// @param episode The episode's index.
/// @return `SeedTree(seed).stream(Stream::evaluation).child(episode).seed()`.
[[nodiscard]] inline std::uint64_t episode_seed(std::uint64_t seed, std::size_t episode) noexcept {
  return SeedTree{seed}.stream(Stream::evaluation).child(episode).seed();
}
/// @brief The controller's seed of an evaluation episode.
/// @param seed The evaluation's seed.
/// @param episode The episode's index.
/// @return `SeedTree(seed).stream(Stream::sampling).child(episode).seed()`.
[[nodiscard]] inline std::uint64_t controller_seed(std::uint64_t seed, std::size_t episode) noexcept {
  return SeedTree{seed}.stream(Stream::sampling).child(episode).seed();
}

/// @brief Plays one episode.
/// @tparam Reward The world's reward spec.
/// @param world The world.
/// @param controller Picks the actions.
/// @param world_seed The reset seed.
/// @param control_seed The controller's seed.
/// @param observer Watches the episode (may be null).
/// @return The summary.
template <class Reward>
EpisodeResult run_episode(BasicWorld<Reward>& world, Controller& controller, std::uint64_t world_seed,
                          std::uint64_t control_seed, EpisodeObserver* observer = nullptr) {
  const std::size_t n = world.num_agents();
  const std::size_t width = world.max_action_count();
  std::vector<float> observations(n * world.observation_size());
  std::vector<float> rewards(n);
  std::vector<std::uint8_t> mask(n * width, 1);
  std::vector<int> actions(n, 0);
  world.reset(world_seed, observations);
  controller.reset(control_seed);
  if (observer != nullptr) observer->on_reset(world.world(), world_seed);
  EpisodeResult result;
  result.seed = world_seed;
  for (;;) {
    world.action_mask(mask);
    const Decision decision{world.world(), world.agents(), observations, world.observation_size(), mask, width};
    controller.act(decision, actions);
    const StepOutcome outcome = world.step(actions, observations, rewards);
    for (float r : rewards) result.total_return += r;
    if (observer != nullptr) observer->on_step(world.world(), actions, world.events(), rewards);
    if (outcome.done()) {
      result.terminated = outcome.terminated;
      result.truncated = outcome.truncated;
      break;
    }
  }
  const WorldState& s = world.world();
  result.steps = s.t;
  result.coverage = s.coverage();
  result.illegal_moves = s.illegal_moves;
  result.reconfigurations = s.reconfigurations;
  if (observer != nullptr) observer->on_end(result);
  return result;
}

/// @brief Plays @p episodes episodes (episode `e` uses episode_seed(seed, e) and
/// controller_seed(seed, e)) and summarises them.
/// @tparam Reward The world's reward spec.
/// @param world The world.
/// @param controller Picks the actions.
/// @param episodes How many episodes.
/// @param seed The evaluation's seed.
/// @param observer_for Gives the observer of each episode (may return null; may be empty).
/// @return The summary.
template <class Reward>
EvaluationSummary evaluate(BasicWorld<Reward>& world, Controller& controller, std::size_t episodes, std::uint64_t seed,
                           const std::function<EpisodeObserver*(std::size_t)>& observer_for = {}) {
  EvaluationSummary summary;
  for (std::size_t e = 0; e < episodes; ++e) {
    EpisodeObserver* observer = observer_for ? observer_for(e) : nullptr;
    summary.episodes.push_back(run_episode(world, controller, episode_seed(seed, e), controller_seed(seed, e), observer));
  }
  return summarise(std::move(summary.episodes));
}

}  // namespace decpomdp::smorphi
