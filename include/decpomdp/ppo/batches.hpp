/// @file batches.hpp
/// @brief PPO's operations between collection and the gradient steps, on the Rollout and
/// the Minibatch alone: a network group's samples and training sequences, their value
/// targets and normalised advantages, the minibatch layout the gradient shards read, and
/// how much of the returns' variance the values explained.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/rollout.hpp"
#include "decpomdp/ppo/value_norm.hpp"

namespace decpomdp::ppo {

/// @brief Network group @p group's samples, in step, agent, environment order, and its
/// training sequences, each named by its first sample (a step that is a multiple of
/// @p sequence_length; with 1, every sample).
/// @param r The rollout.
/// @param actors Which agent uses which network.
/// @param group The network group.
/// @param sequence_length Steps per training sequence.
/// @param samples Receives the samples.
/// @param sequences Receives the sequences' first samples.
inline void group_samples(const Rollout& r, const Actors& actors, std::size_t group, std::size_t sequence_length,
                          std::vector<std::size_t>& samples, std::vector<std::size_t>& sequences) {
  samples.clear();
  for (std::size_t t = 0; t < r.steps; ++t) {
    for (std::size_t a = 0; a < r.agents; ++a) {
      if (actors.group_of(a) != group) continue;
      for (std::size_t e = 0; e < r.envs; ++e) samples.push_back(r.index(t, a, e));
    }
  }
  sequences.clear();
  for (std::size_t i : samples) {
    if ((i / r.per_step()) % sequence_length == 0) sequences.push_back(i);
  }
}

/// @brief Writes the samples' value targets, their returns on the critic's scale (the
/// normaliser first learns the returns' scale when @p learn_scale), then, when
/// @p normalize, standardises their advantages (mean 0, standard deviation 1).
/// @param r The rollout (returns and advantages computed).
/// @param samples One network group's samples.
/// @param norm That group's value normaliser.
/// @param learn_scale Update the normaliser with these returns.
/// @param normalize Standardise the advantages.
/// @param returns Scratch for the samples' returns.
inline void write_targets_and_advantages(Rollout& r, std::span<const std::size_t> samples, ValueNormalizer& norm,
                                         bool learn_scale, bool normalize, std::vector<float>& returns) {
  returns.clear();
  for (std::size_t i : samples) returns.push_back(r.returns[i]);
  if (learn_scale) norm.update(returns);
  for (std::size_t i : samples) r.targets[i] = static_cast<float>(norm.normalize(r.returns[i]));
  if (!normalize || samples.empty()) return;
  double mean = 0.0;
  for (std::size_t i : samples) mean += r.advantages[i];
  mean /= static_cast<double>(samples.size());
  double var = 0.0;
  for (std::size_t i : samples) var += (r.advantages[i] - mean) * (r.advantages[i] - mean);
  const double sd = std::sqrt(var / static_cast<double>(samples.size()));
  for (std::size_t i : samples) r.advantages[i] = static_cast<float>((r.advantages[i] - mean) / (sd + 1e-8));
}

/// @brief Copies the picked sequences into the minibatch in the order the gradient shards
/// read them: shard k holds sequences [kq, (k+1)q) with q = shard_columns / L, time-major
/// inside the shard (step t of its sequence s at column k * shard_columns + t * q_k + s,
/// q_k the shard's sequence count), with each sequence's entering states and every
/// column's episode start for recurrent networks. With L = 1 column j is sample picked[j].
/// @param r The rollout.
/// @param picked The sequences' first samples.
/// @param sequence_length L, steps per sequence.
/// @param shard_columns Samples per gradient shard (a multiple of L).
/// @param out The minibatch.
inline void gather_sequences(const Rollout& r, std::span<const std::size_t> picked, std::size_t sequence_length,
                             std::size_t shard_columns, Minibatch& out) {
  const std::size_t L = sequence_length, per_shard = shard_columns / L, K = r.width;
  for (std::size_t j = 0; j < picked.size() * L; ++j) {
    const std::size_t sequence = j / L, t = j % L, shard = sequence / per_shard;
    const std::size_t in_shard = std::min(per_shard, picked.size() - shard * per_shard);
    const std::size_t i = picked[sequence] + t * r.per_step();
    const std::size_t column = shard * shard_columns + t * in_shard + sequence % per_shard;
    if (!r.starts.empty()) {
      out.starts[column] = r.starts[i];
      if (t == 0 && r.memory.rows() > 0) {
        out.memory.col(static_cast<Eigen::Index>(sequence)) = r.memory.col(static_cast<Eigen::Index>(i));
      }
      if (t == 0 && r.critic_memory.rows() > 0) {
        out.critic_memory.col(static_cast<Eigen::Index>(sequence)) = r.critic_memory.col(static_cast<Eigen::Index>(i));
      }
    }
    const auto from = static_cast<Eigen::Index>(i), to = static_cast<Eigen::Index>(column);
    out.actor_inputs.col(to) = r.actor_inputs.col(from);
    out.critic_inputs.col(to) = r.critic_inputs.col(from);
    std::copy_n(r.masks.begin() + static_cast<std::ptrdiff_t>(i * K), K,
                out.masks.begin() + static_cast<std::ptrdiff_t>(column * K));
    out.actions[column] = r.actions[i];
    out.old_log_probs[column] = r.log_probs[i];
    out.advantages[column] = r.advantages[i];
    out.targets[column] = r.targets[i];
    out.old_values[column] = r.values[i];
  }
}

/// @brief How much of the returns' variance the value estimates explain:
/// `1 - Var(returns - estimates) / Var(returns)` over every sample.
/// @param r The rollout (returns computed).
/// @return The fraction (1: perfect; 0 when the returns do not vary).
[[nodiscard]] inline double explained_variance(const Rollout& r) {
  const auto n = static_cast<double>(r.size());
  double mean_y = 0.0, mean_d = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    mean_y += r.returns[i];
    mean_d += r.returns[i] - r.estimates[i];
  }
  mean_y /= n;
  mean_d /= n;
  double var_y = 0.0, var_d = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    var_y += (r.returns[i] - mean_y) * (r.returns[i] - mean_y);
    const double d = r.returns[i] - r.estimates[i] - mean_d;
    var_d += d * d;
  }
  return var_y > 0.0 ? 1.0 - var_d / var_y : 0.0;
}

}  // namespace decpomdp::ppo
