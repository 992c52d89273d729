/// @file evaluate.hpp
/// @brief Deterministic evaluation of a decentralised policy on fixed environments with
/// fixed episode seeds, greedy or sampled.
///
/// Episode k of evaluation environment j starts from the seed
/// `SeedTree{seed}.stream(Stream::evaluation).child(j).child(k)`, and in sampled mode draws
/// its actions from a generator seeded by the same node's "sampling" child, so every
/// evaluation of a run (and of any run with the same evaluation seed) plays the same
/// episodes with the same randomness. Environments run in parallel, each on one thread,
/// and results are combined in environment order: the numbers never depend on threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/concepts.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/ppo/stats.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp::train {

/// @brief Results of one evaluation in both modes.
struct EvaluationResult {
  ppo::EpisodeStats greedy;   ///< most likely actions
  ppo::EpisodeStats sampled;  ///< actions drawn from the policy
};

/// @brief Runs fixed evaluation episodes on its own environments.
/// @tparam Env The environment type.
template <Environment Env>
class Evaluator {
 public:
  /// @brief Takes ownership of the evaluation environments.
  /// @param envs The environments, all with the same spaces (may be empty: evaluations
  /// then report no episodes).
  /// @param seed Root of the episode seeds.
  /// @param episodes Episodes per environment and mode.
  /// @param max_steps Longest allowed episode.
  /// @throws std::invalid_argument if the environments' spaces differ.
  Evaluator(std::vector<Env> envs, std::uint64_t seed, std::uint64_t episodes, std::uint64_t max_steps)
      : envs_(std::move(envs)), seeds_(SeedTree{seed}.stream(Stream::evaluation)), episodes_(episodes),
        max_steps_(max_steps) {
    for (std::size_t j = 0; j < envs_.size(); ++j) {
      const ppo::Spaces s = ppo::spaces_of(envs_[j]);
      if (j == 0) spaces_ = s;
      if (!(s == spaces_)) {
        throw std::invalid_argument("evaluation environment " + std::to_string(j) +
                                    " has other sizes than evaluation environment 0");
      }
      Buffers b;
      b.observations.resize(s.agents * s.observation_size);
      b.rewards.resize(s.agents);
      b.masks.resize(MaskedEnvironment<Env> ? s.agents * s.action_width : 0);
      b.actions.resize(s.agents);
      buffers_.push_back(std::move(b));
    }
    records_.resize(envs_.size() * episodes_);
  }

  /// @brief Number of environments.
  /// @return The count.
  [[nodiscard]] std::size_t size() const noexcept { return envs_.size(); }
  /// @brief Episodes per environment and mode.
  /// @return The count.
  [[nodiscard]] std::uint64_t episodes() const noexcept { return episodes_; }
  /// @brief One environment.
  /// @param j Its index.
  /// @return A const reference.
  [[nodiscard]] const Env& env(std::size_t j) const { return envs_.at(j); }
  /// @brief The record of one episode of the last run().
  /// @param j Environment index.
  /// @param k Episode index.
  /// @return The record.
  [[nodiscard]] const EpisodeRecord& record(std::size_t j, std::size_t k) const {
    return records_.at(j * episodes_ + k);
  }

  /// @brief The seed of an evaluation episode.
  /// @param j Environment index.
  /// @param k Episode index.
  /// @return The seed its reset() receives.
  [[nodiscard]] std::uint64_t episode_seed(std::size_t j, std::size_t k) const {
    return seeds_.child(j).child(k).seed();
  }

  /// @brief Plays every environment's episodes with a policy.
  /// @param actors The policy.
  /// @param greedy Most likely actions (else sampled).
  /// @param pool Threads to spread the environments over.
  /// @return The episodes' statistics, combined in environment then episode order.
  /// @throws std::invalid_argument if the environments do not fit the policy;
  /// std::runtime_error if an episode exceeds the step limit.
  ppo::EpisodeStats run(const ppo::Actors& actors, bool greedy, ThreadPool& pool) {
    if (!envs_.empty() && !(actors.spaces() == spaces_)) {
      throw std::invalid_argument("evaluation: the policy was trained for spaces " + to_json(actors.spaces()).dump() +
                                  ", the evaluation environments have " + to_json(spaces_).dump());
    }
    pool.parallel_for(envs_.size(), [&](std::size_t j) { play(actors, greedy, j); });
    ppo::EpisodeAccumulator total;
    for (const EpisodeRecord& r : records_) total.add(r);
    return total.stats();
  }

  /// @brief Greedy and sampled evaluations.
  /// @param actors The policy.
  /// @param pool Threads.
  /// @return Both results.
  EvaluationResult evaluate(const ppo::Actors& actors, ThreadPool& pool) {
    EvaluationResult out;
    out.greedy = run(actors, true, pool);
    out.sampled = run(actors, false, pool);
    return out;
  }

 private:
  struct Buffers {
    std::vector<float> observations;
    std::vector<float> rewards;
    std::vector<std::uint8_t> masks;
    std::vector<int> actions;
    ppo::ActWorkspace workspace;
  };

  void play(const ppo::Actors& actors, bool greedy, std::size_t j) {
    Env& env = envs_[j];
    Buffers& b = buffers_[j];
    for (std::uint64_t k = 0; k < episodes_; ++k) {
      const SeedTree node = seeds_.child(j).child(k);
      Rng rng = node.child("sampling").rng();
      env.reset(node.seed(), b.observations);
      ppo::Actors::begin_episode(b.workspace);
      EpisodeRecord& rec = records_[j * episodes_ + k];
      rec = EpisodeRecord{};
      for (;;) {
        if constexpr (MaskedEnvironment<Env>) env.action_mask(b.masks);
        actors.act(b.observations, b.masks, b.actions, rng, greedy, b.workspace);
        const StepOutcome outcome = env.step(b.actions, b.observations, b.rewards);
        for (float r : b.rewards) rec.total_return += r;
        ++rec.length;
        if (outcome.done()) {
          rec.terminated = outcome.terminated;
          break;
        }
        if (rec.length >= max_steps_) {
          throw std::runtime_error("evaluation: episode " + std::to_string(k) + " of evaluation environment " +
                                   std::to_string(j) + " ran past eval_max_steps = " + std::to_string(max_steps_) +
                                   " steps without ending");
        }
      }
      if constexpr (ReportsMetrics<Env>) {
        for (const Metric& m : env.metrics()) {
          if (rec.metric_count == EpisodeRecord::max_metrics) break;
          rec.metrics[rec.metric_count++] = m;
        }
      }
    }
  }

  std::vector<Env> envs_;
  SeedTree seeds_;
  std::uint64_t episodes_ = 0;
  std::uint64_t max_steps_ = 0;
  ppo::Spaces spaces_;
  std::vector<Buffers> buffers_;
  std::vector<EpisodeRecord> records_;
};

}  // namespace decpomdp::train
