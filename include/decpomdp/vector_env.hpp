/// @file vector_env.hpp
/// @brief Steps E copies of an environment on a fixed thread pool, with automatic resets.
///
/// Environment `i` plays episode `k` with the seed `seeds.child(i).child(k)`, and each
/// environment writes only its own slices of the shared buffers, so every result is
/// bit-identical for any number of threads. Spread over processes (spread_over()), each
/// process steps its block of the environments and every process then holds every
/// environment's results, so the same holds for any split over processes.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/concepts.hpp"
#include "decpomdp/distributed/group.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/thread_pool.hpp"

namespace decpomdp {

/// @brief The summary of one finished episode.
struct EpisodeRecord {
  /// @brief Most metrics an environment may report (more are ignored).
  static constexpr std::size_t max_metrics = 8;
  double total_return = 0.0;                  ///< sum over steps and agents of the rewards
  std::uint64_t length = 0;                   ///< steps in the episode
  bool terminated = false;                    ///< it ended in a terminal state (else truncated)
  std::array<Metric, max_metrics> metrics{};  ///< the environment's metrics at the end
  std::size_t metric_count = 0;               ///< how many entries of `metrics` are set
};

/// @brief What it takes to put a VectorEnv back exactly where it was: per environment, the
/// episode counter, the running return and the actions of the current episode, which are
/// replayed from the episode's seed (environments are deterministic given seed and actions).
struct VectorEnvSnapshot {
  std::vector<std::uint64_t> episodes_started;  ///< per env: episodes begun so far
  std::vector<double> running_return;           ///< per env: return of the current episode so far
  std::vector<std::vector<int>> actions;        ///< per env: joint actions of the current episode
};

/// @brief Options of a VectorEnv.
struct VectorEnvOptions {
  bool write_states = true;    ///< compute each env's global state after every step
  bool record_actions = true;  ///< keep the current episode's actions (needed by snapshot())
};

/// @brief E environments stepped together, with buffers laid out for batched inference.
///
/// Buffers are env-major then agent-major: agent `a` of env `e` is row `e * agents + a`.
/// After a step, an environment whose episode ended has been reset already; its final
/// observations and state are in final_observations() / final_states(), and its
/// EpisodeRecord in episode(e).
/// @tparam Env The environment type.
template <Environment Env>
class VectorEnv {
 public:
  /// @brief Takes ownership of the environments.
  /// @param envs At least one environment; all with the same sizes.
  /// @param seeds Where episode seeds come from (for example the run's environments stream).
  /// @param pool The threads to step on; must outlive this object.
  /// @param options What to compute every step.
  VectorEnv(std::vector<Env> envs, SeedTree seeds, ThreadPool& pool, VectorEnvOptions options = {})
      : envs_(std::move(envs)), seeds_(seeds), pool_(&pool), options_(options) {
    if (envs_.empty()) throw std::invalid_argument("VectorEnv: needs at least one environment");
    const Env& first = envs_.front();
    agents_ = first.num_agents();
    obs_size_ = first.observation_size();
    state_size_ = first.state_size();
    max_actions_ = decpomdp::max_action_count(first);
    for (const Env& e : envs_) {
      if (e.num_agents() != agents_ || e.observation_size() != obs_size_ || e.state_size() != state_size_ ||
          decpomdp::max_action_count(e) != max_actions_) {
        throw std::invalid_argument("VectorEnv: all environments must have the same agent count and sizes");
      }
    }
    const std::size_t n = envs_.size();
    observations_.resize(n * agents_ * obs_size_);
    final_observations_.resize(observations_.size());
    states_.resize(options_.write_states ? n * state_size_ : 0);
    final_states_.resize(states_.size());
    rewards_.resize(n * agents_);
    masks_.assign(n * agents_ * max_actions_, 1);
    outcomes_.resize(n);
    records_.resize(n);
    episodes_started_.assign(n, 0);
    running_return_.assign(n, 0.0);
    running_length_.assign(n, 0);
    actions_.resize(n);
  }

  /// @brief Number of environments.
  /// @return E.
  [[nodiscard]] std::size_t num_envs() const noexcept { return envs_.size(); }
  /// @brief Agents per environment.
  /// @return The agent count.
  [[nodiscard]] std::size_t num_agents() const noexcept { return agents_; }
  /// @brief Length of one agent's observation.
  /// @return The observation size.
  [[nodiscard]] std::size_t observation_size() const noexcept { return obs_size_; }
  /// @brief Length of one environment's global state.
  /// @return The state size.
  [[nodiscard]] std::size_t state_size() const noexcept { return state_size_; }
  /// @brief Width of the action masks (largest action count of any agent).
  /// @return The action count.
  [[nodiscard]] std::size_t max_action_count() const noexcept { return max_actions_; }

  /// @brief Spreads the environments over processes: from now on this process steps only
  /// its block of them (Group::block()), and every step, reset and restore hands each
  /// environment's observations, states, masks, rewards, outcomes and episode records to
  /// every process. An environment of another process's block is never stepped here, so
  /// env(e) of one is stale. Every process must make the same calls.
  /// @param group The processes; must outlive this object.
  void spread_over(distributed::Group& group) { group_ = &group; }

  /// @brief Starts episode 0 in every environment.
  void reset() {
    std::fill(episodes_started_.begin(), episodes_started_.end(), 0);
    for (std::vector<int>& a : actions_) a.clear();
    const distributed::Block mine = group_->block(envs_.size());
    pool_->parallel_for(mine.size(), [&](std::size_t i) { begin_episode(mine.begin + i); });
    for (std::size_t e = 0; e < envs_.size(); ++e) {
      if (mine.contains(e)) continue;  // (alone, every environment is)
      episodes_started_[e] = 1;
      running_return_[e] = 0.0;
      running_length_[e] = 0;
    }
    share_results({});
  }

  /// @brief Steps every environment once; ended episodes are recorded and restarted.
  /// @param joint_actions One action per agent per env, env-major (`num_envs() * num_agents()`).
  void step(std::span<const int> joint_actions) {
    if (joint_actions.size() != envs_.size() * agents_) {
      throw std::invalid_argument("VectorEnv::step: expected " + std::to_string(envs_.size() * agents_) +
                                  " actions, got " + std::to_string(joint_actions.size()));
    }
    const distributed::Block mine = group_->block(envs_.size());
    pool_->parallel_for(mine.size(), [&](std::size_t i) {
      const std::size_t e = mine.begin + i;
      step_one(e, joint_actions.subspan(e * agents_, agents_));
    });
    share_results(joint_actions);
  }

  /// @brief Current observations, `num_envs() * num_agents()` rows of observation_size().
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const float> observations() const noexcept { return observations_; }
  /// @brief Current global states, `num_envs()` rows of state_size() (empty if not written).
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const float> states() const noexcept { return states_; }
  /// @brief Rewards of the last step, one per agent per env.
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const float> rewards() const noexcept { return rewards_; }
  /// @brief Action masks for the current observations (all ones unless the environment is
  /// a MaskedEnvironment), `num_envs() * num_agents()` rows of max_action_count().
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const std::uint8_t> action_masks() const noexcept { return masks_; }
  /// @brief How the last step ended each environment's episode.
  /// @return One outcome per env.
  [[nodiscard]] std::span<const StepOutcome> outcomes() const noexcept { return outcomes_; }
  /// @brief Observations at the end of the episodes that ended in the last step (rows of
  /// other environments are stale).
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const float> final_observations() const noexcept { return final_observations_; }
  /// @brief Global states at the end of the episodes that ended in the last step.
  /// @return A view of the buffer.
  [[nodiscard]] std::span<const float> final_states() const noexcept { return final_states_; }
  /// @brief The record of environment @p e's last finished episode.
  /// @param e Environment index.
  /// @return The record.
  [[nodiscard]] const EpisodeRecord& episode(std::size_t e) const { return records_.at(e); }
  /// @brief One environment.
  /// @param e Environment index.
  /// @return A reference to it.
  [[nodiscard]] Env& env(std::size_t e) { return envs_.at(e); }
  /// @brief One environment.
  /// @param e Environment index.
  /// @return A const reference to it.
  [[nodiscard]] const Env& env(std::size_t e) const { return envs_.at(e); }

  /// @brief Everything needed to restore the current position (requires record_actions).
  /// @return The snapshot.
  [[nodiscard]] VectorEnvSnapshot snapshot() const {
    if (!options_.record_actions) {
      throw std::logic_error("VectorEnv::snapshot: needs VectorEnvOptions::record_actions");
    }
    return {episodes_started_, running_return_, actions_};
  }

  /// @brief Puts the environments where a snapshot was taken: restarts each current episode
  /// from its seed and replays its actions.
  /// @param snap A snapshot of a VectorEnv with the same environments.
  void restore(const VectorEnvSnapshot& snap) {
    const std::size_t n = envs_.size();
    if (snap.episodes_started.size() != n || snap.running_return.size() != n || snap.actions.size() != n) {
      throw std::invalid_argument("VectorEnv::restore: snapshot has a different number of environments");
    }
    for (std::size_t e = 0; e < n; ++e) {
      if (snap.episodes_started[e] == 0 || snap.actions[e].size() % agents_ != 0) {
        throw std::invalid_argument("VectorEnv::restore: snapshot of env " + std::to_string(e) + " is malformed");
      }
    }
    const distributed::Block mine = group_->block(n);
    distributed::together(*group_, [&] { replay(snap, mine); },
                          "VectorEnv::restore: another process could not replay its environments");
    if (!group_->spread()) return;
    for (std::size_t e = 0; e < n; ++e) {
      if (mine.contains(e)) continue;
      episodes_started_[e] = snap.episodes_started[e];
      running_return_[e] = snap.running_return[e];
      running_length_[e] = snap.actions[e].size() / agents_;
      if (options_.record_actions) actions_[e] = snap.actions[e];
    }
    share_results({});
  }

 private:
  template <class T>
  static std::span<T> rows(std::vector<T>& buffer, std::size_t e, std::size_t width) {
    return std::span<T>(buffer).subspan(e * width, width);
  }

  // Restarts the current episodes of a block of environments from their seeds and replays
  // their actions.
  void replay(const VectorEnvSnapshot& snap, distributed::Block block) {
    pool_->parallel_for(block.size(), [&](std::size_t i) {
      const std::size_t e = block.begin + i;
      episodes_started_[e] = snap.episodes_started[e] - 1;
      begin_episode(e);
      const std::vector<int>& history = snap.actions[e];
      for (std::size_t k = 0; k < history.size(); k += agents_) {
        const StepOutcome outcome = envs_[e].step(std::span<const int>(history).subspan(k, agents_),
                                                  rows(observations_, e, agents_ * obs_size_),
                                                  rows(rewards_, e, agents_));
        if (outcome.done()) throw std::runtime_error("VectorEnv::restore: replayed episode ended early");
        if (options_.record_actions) actions_[e].insert(actions_[e].end(), history.begin() + k, history.begin() + k + agents_);
      }
      running_length_[e] = history.size() / agents_;
      running_return_[e] = snap.running_return[e];
      outcomes_[e] = StepOutcome{};
      write_after_step(e);
    });
  }

  void begin_episode(std::size_t e) {
    const std::uint64_t seed = seeds_.child(e).child(episodes_started_[e]).seed();
    ++episodes_started_[e];
    envs_[e].reset(seed, rows(observations_, e, agents_ * obs_size_));
    running_return_[e] = 0.0;
    running_length_[e] = 0;
    actions_[e].clear();
    write_after_step(e);
  }

  void write_after_step(std::size_t e) {
    if (options_.write_states) envs_[e].state(rows(states_, e, state_size_));
    if constexpr (MaskedEnvironment<Env>) envs_[e].action_mask(rows(masks_, e, agents_ * max_actions_));
  }

  void step_one(std::size_t e, std::span<const int> actions) {
    auto obs = rows(observations_, e, agents_ * obs_size_);
    auto rew = rows(rewards_, e, agents_);
    const StepOutcome outcome = envs_[e].step(actions, obs, rew);
    outcomes_[e] = outcome;
    if (options_.record_actions) actions_[e].insert(actions_[e].end(), actions.begin(), actions.end());
    for (float r : rew) running_return_[e] += r;
    ++running_length_[e];
    if (!outcome.done()) {
      write_after_step(e);
      return;
    }
    EpisodeRecord& rec = records_[e];
    rec.total_return = running_return_[e];
    rec.length = running_length_[e];
    rec.terminated = outcome.terminated;
    rec.metric_count = 0;
    if constexpr (ReportsMetrics<Env>) {
      for (const Metric& m : envs_[e].metrics()) {
        if (rec.metric_count == EpisodeRecord::max_metrics) break;
        rec.metrics[rec.metric_count++] = m;
      }
    }
    std::copy(obs.begin(), obs.end(), rows(final_observations_, e, agents_ * obs_size_).begin());
    if (options_.write_states) envs_[e].state(rows(final_states_, e, state_size_));
    begin_episode(e);
  }

  // After this process stepped its block (with @p joint_actions; empty after a reset or a
  // restore, whose callers keep the bookkeeping): every process receives every
  // environment's results, and keeps the episode bookkeeping of the environments it did
  // not step as step_one() would have.
  void share_results(std::span<const int> joint_actions) {
    if (!group_->spread()) return;
    const std::size_t n = envs_.size();
    group_->gather_blocks(std::span<StepOutcome>(outcomes_), n, 1);
    group_->gather_blocks(std::span<float>(observations_), n, agents_ * obs_size_);
    if (options_.write_states) group_->gather_blocks(std::span<float>(states_), n, state_size_);
    group_->gather_blocks(std::span<float>(rewards_), n, agents_);
    group_->gather_blocks(std::span<std::uint8_t>(masks_), n, agents_ * max_actions_);
    // The ends of episodes only in a step where one ended (every process knows the outcomes now).
    if (std::any_of(outcomes_.begin(), outcomes_.end(), [](const StepOutcome& o) { return o.done(); })) {
      group_->gather_blocks(std::span<float>(final_observations_), n, agents_ * obs_size_);
      if (options_.write_states) group_->gather_blocks(std::span<float>(final_states_), n, state_size_);
      group_->gather_blocks(std::span<EpisodeRecord>(records_), n, 1);
    }
    if (joint_actions.empty()) return;
    const distributed::Block mine = group_->block(n);
    for (std::size_t e = 0; e < n; ++e) {
      if (mine.contains(e)) continue;
      // A received record's metric names point into the other process: take this one's
      // (an environment's metric names do not depend on its state).
      if constexpr (ReportsMetrics<Env>) {
        if (outcomes_[e].done()) {
          std::size_t m = 0;
          for (const Metric& local : envs_[e].metrics()) {
            if (m == records_[e].metric_count) break;
            records_[e].metrics[m++].name = local.name;
          }
        }
      }
      for (float r : rows(rewards_, e, agents_)) running_return_[e] += r;
      ++running_length_[e];
      if (outcomes_[e].done()) {  // begin_episode()
        ++episodes_started_[e];
        running_return_[e] = 0.0;
        running_length_[e] = 0;
        actions_[e].clear();
      } else if (options_.record_actions) {
        const auto taken = joint_actions.subspan(e * agents_, agents_);
        actions_[e].insert(actions_[e].end(), taken.begin(), taken.end());
      }
    }
  }

  std::vector<Env> envs_;
  SeedTree seeds_;
  ThreadPool* pool_;
  distributed::Group* group_ = &distributed::solo();
  VectorEnvOptions options_;
  std::size_t agents_ = 0;
  std::size_t obs_size_ = 0;
  std::size_t state_size_ = 0;
  std::size_t max_actions_ = 0;
  std::vector<float> observations_;
  std::vector<float> final_observations_;
  std::vector<float> states_;
  std::vector<float> final_states_;
  std::vector<float> rewards_;
  std::vector<std::uint8_t> masks_;
  std::vector<StepOutcome> outcomes_;
  std::vector<EpisodeRecord> records_;
  std::vector<std::uint64_t> episodes_started_;
  std::vector<double> running_return_;
  std::vector<std::uint64_t> running_length_;
  std::vector<std::vector<int>> actions_;
};

}  // namespace decpomdp
