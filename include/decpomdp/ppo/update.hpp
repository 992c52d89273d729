/// @file ppo/update.hpp
/// @brief PPO's update, a function of the LearnerState and the Workspace (workspace.hpp):
/// advantages by GAE over the collected rollout, then for each network group its value
/// targets and standardised advantages (batches.hpp), and `epochs` passes over its training
/// sequences in shuffled minibatches, one clipped-surrogate and value-loss gradient and one
/// Adam step each for actor and critic.
///
/// A minibatch's gradient is the sum, in shard order, of shards of `ppo::chunk` samples
/// (whole sequences) computed on the threads, and spread over processes on the processes:
/// the same numbers for any thread count or split.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <span>

#include "decpomdp/distributed/group.hpp"
#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/ppo/batches.hpp"
#include "decpomdp/ppo/gae.hpp"
#include "decpomdp/ppo/learner_state.hpp"
#include "decpomdp/ppo/loss.hpp"
#include "decpomdp/ppo/stats.hpp"
#include "decpomdp/ppo/workspace.hpp"
#include "decpomdp/thread_pool.hpp"

namespace decpomdp::ppo {

namespace detail {

// A shard's statistics: policy loss, value loss, entropy, KL, clipped samples.
using ShardLosses = std::array<double, 5>;
inline ShardLosses shard_losses(const Scratch& s) { return {s.policy_loss, s.value_loss, s.entropy, s.kl, s.clipped}; }

// Sums over an update's gradient steps, for its UpdateStats.
struct UpdateSums {
  ShardLosses losses{};
  double samples = 0, actor_norm = 0, critic_norm = 0;
  std::uint64_t steps = 0;
};

// One shard of a minibatch: forward, per-sample loss gradients, backward, for both networks.
inline void shard_gradients(const Setup& setup, const LearnerState& state, const Workspace& w, std::size_t g,
                            std::size_t begin, std::size_t count, double inv_m, Scratch& s) {
  s.actor_grad.setZero();
  s.critic_grad.setZero();
  s.policy_loss = s.value_loss = s.entropy = s.kl = s.clipped = 0.0;
  const std::size_t K = w.rollout.width;
  const auto first = static_cast<Eigen::Index>(begin);
  const auto n = static_cast<Eigen::Index>(count);
  const auto actor_in = w.minibatch.actor_inputs.middleCols(first, n);
  const auto logits = [&] {
    if (state.actors.recurrent() == 0) return nn::forward(state.actors.net(g), actor_in, s.actor);
    // The shard holds whole sequences, time-major, each from its recorded entering state.
    const std::size_t L = sequence_length(setup.config);
    return nn::forward(
        state.actors.net(g), actor_in, s.actor,
        w.minibatch.memory.middleCols(static_cast<Eigen::Index>(begin / L), static_cast<Eigen::Index>(count / L)),
        std::span<const std::uint8_t>(w.minibatch.starts).subspan(begin, count));
  }();
  auto dlogits = nn::output_gradient(s.actor);
  const auto entropy_weight = static_cast<float>(-setup.config.entropy_coef * inv_m);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto i = static_cast<std::size_t>(first + j);
    const std::span<const std::uint8_t> mask(w.minibatch.masks.data() + i * K, K);
    nn::masked_log_softmax<float>(std::span<const float>(logits.col(j).data(), K), mask, s.log_probs);
    const int action = w.minibatch.actions[i];
    const PolicyTerms p = clipped_surrogate(s.log_probs[static_cast<std::size_t>(action)], w.minibatch.old_log_probs[i],
                                            w.minibatch.advantages[i], setup.config.clip);
    const float h = nn::entropy<float>(s.log_probs, mask);
    nn::log_prob_entropy_gradient<float>(s.log_probs, mask, action, static_cast<float>(p.d_log_prob * inv_m),
                                         entropy_weight, std::span<float>(dlogits.col(j).data(), K));
    s.policy_loss += p.loss;
    s.entropy += h;
    s.kl += p.approx_kl;
    s.clipped += p.clipped ? 1.0 : 0.0;
  }
  nn::backward(state.actors.net(g), actor_in, s.actor, s.actor_grad);
  const auto critic_in = w.minibatch.critic_inputs.middleCols(first, n);
  const auto v = [&] {
    if (setup.config.critic_recurrent == 0) return nn::forward(state.critics[g], critic_in, s.critic);
    const std::size_t L = sequence_length(setup.config);
    return nn::forward(state.critics[g], critic_in, s.critic,
                       w.minibatch.critic_memory.middleCols(static_cast<Eigen::Index>(begin / L),
                                                            static_cast<Eigen::Index>(count / L)),
                       std::span<const std::uint8_t>(w.minibatch.starts).subspan(begin, count));
  }();
  auto dv = nn::output_gradient(s.critic);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto i = static_cast<std::size_t>(first + j);
    const ValueTerms vt = value_loss(v(0, j), w.minibatch.old_values[i], w.minibatch.targets[i],
                                     setup.config.value_clip, setup.config.huber_delta);
    dv(0, j) = static_cast<float>(setup.config.value_coef * vt.d_value * inv_m);
    s.value_loss += vt.loss;
  }
  nn::backward(state.critics[g], critic_in, s.critic, s.critic_grad);
}

// Adds one shard to the minibatch's sums (the gradients to w.actor_total and w.critic_total).
template <class ActorGrad, class CriticGrad>
void add_shard(Workspace& w, const ActorGrad& actor, const CriticGrad& critic, const ShardLosses& losses,
               ShardLosses& sums) {
  w.actor_total += actor;
  w.critic_total += critic;
  for (std::size_t k = 0; k < losses.size(); ++k) sums[k] += losses[k];
}

// Spread: a shard's gradients and statistics as one record of record_size() floats (the
// statistics' bytes after the gradients); w.shard_records keeps this process's shards.
[[nodiscard]] inline std::size_t record_size(const Workspace& w) noexcept {
  return static_cast<std::size_t>(w.actor_total.size() + w.critic_total.size()) + 2 * 5;
}
inline void write_record(const nn::Vector<float>& actor, const nn::Vector<float>& critic, const ShardLosses& losses,
                         float* out) {
  std::copy_n(actor.data(), actor.size(), out);
  std::copy_n(critic.data(), critic.size(), out + actor.size());
  std::memcpy(out + actor.size() + critic.size(), losses.data(), sizeof(losses));
}
inline void pack_shard(Workspace& w, const Scratch& s, std::size_t slot) {
  const std::size_t stride = record_size(w);
  if (w.shard_records.size() < (slot + 1) * stride) w.shard_records.resize((slot + 1) * stride);
  write_record(s.actor_grad, s.critic_grad, shard_losses(s), w.shard_records.data() + slot * stride);
}
// Spread: the sum of a minibatch's shards in shard order, passed along the processes that
// hold shards: each receives the sum of the shards before its block from the previous
// one, adds its own (packed, slot k = its k-th) and passes the sum on; the last one's sum
// goes to all. The additions are one process's, in its order; a process receives two
// gradients' worth.
inline void chain_shards(const Setup& setup, Workspace& w, std::size_t shards, distributed::Block mine,
                         ShardLosses& sums) {
  const std::size_t stride = record_size(w), rank = setup.group.rank(), ranks = setup.group.size();
  const auto holds = [&](std::size_t r) { return distributed::block_of(shards, r, ranks).size() > 0; };
  std::size_t last = ranks - 1;
  while (!holds(last)) --last;
  const auto P = w.actor_total.size(), Q = w.critic_total.size();
  w.partial.resize(stride);
  const auto read_partial = [&] {
    w.actor_total = Eigen::Map<const nn::Vector<float>>(w.partial.data(), P);
    w.critic_total = Eigen::Map<const nn::Vector<float>>(w.partial.data() + P, Q);
    std::memcpy(sums.data(), w.partial.data() + P + Q, sizeof(sums));
  };
  if (mine.size() > 0) {
    std::size_t previous = rank;
    while (previous > 0 && !holds(previous - 1)) --previous;
    if (previous > 0) {
      setup.group.receive_bytes(std::as_writable_bytes(std::span<float>(w.partial)), previous - 1);
      read_partial();
    }
  }
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const float* record = w.shard_records.data() + k * stride;
    ShardLosses losses{};
    std::memcpy(losses.data(), record + P + Q, sizeof(losses));
    add_shard(w, Eigen::Map<const nn::Vector<float>>(record, P), Eigen::Map<const nn::Vector<float>>(record + P, Q),
              losses, sums);
  }
  write_record(w.actor_total, w.critic_total, sums, w.partial.data());
  if (mine.size() > 0 && rank < last) {
    std::size_t next = rank + 1;
    while (!holds(next)) ++next;
    setup.group.send_bytes(std::as_bytes(std::span<const float>(w.partial)), next);
  }
  setup.group.broadcast_bytes(std::as_writable_bytes(std::span<float>(w.partial)), last);
  read_partial();
}

// The gradient of the m gathered samples of group g into w.actor_total / w.critic_total:
// shards of `chunk` samples computed on the threads (and spread over the processes),
// summed in shard order whoever computed them. Returns the summed losses.
inline ShardLosses minibatch_gradient(const Setup& setup, const LearnerState& state, Workspace& w, std::size_t g,
                                      std::size_t m, double inv_m, ThreadPool& pool) {
  const std::size_t shards = (m + chunk - 1) / chunk;
  const std::size_t slots = std::min(pool.size(), w.scratch.size());
  w.actor_total.setZero();
  w.critic_total.setZero();
  ShardLosses sums{};
  const distributed::Block mine = setup.group.block(shards);
  for (std::size_t wave = mine.begin; wave < mine.end; wave += slots) {
    const std::size_t n = std::min(slots, mine.end - wave);
    pool.parallel_for(n, [&](std::size_t j) {
      const std::size_t begin = (wave + j) * chunk;
      shard_gradients(setup, state, w, g, begin, std::min(chunk, m - begin), inv_m, w.scratch[j]);
    });
    for (std::size_t j = 0; j < n; ++j) {  // fixed order: shard by shard
      if (setup.group.spread()) {
        pack_shard(w, w.scratch[j], wave + j - mine.begin);
      } else {
        add_shard(w, w.scratch[j].actor_grad, w.scratch[j].critic_grad, shard_losses(w.scratch[j]), sums);
      }
    }
  }
  if (setup.group.spread()) chain_shards(setup, w, shards, mine, sums);
  return sums;
}

// One gradient step of network group g on the picked sequences; false (and no step)
// when the minibatch's approximate KL passes 1.5 x target_kl.
inline bool minibatch_step(const Setup& setup, LearnerState& state, Workspace& w, std::size_t g,
                           std::span<const std::size_t> picked, ThreadPool& pool, UpdateSums& sums) {
  const std::size_t m = picked.size() * sequence_length(setup.config);
  gather_sequences(w.rollout, picked, sequence_length(setup.config), chunk, w.minibatch);
  const double inv_m = 1.0 / static_cast<double>(m);
  const ShardLosses losses = minibatch_gradient(setup, state, w, g, m, inv_m, pool);
  if (setup.config.target_kl > 0 && losses[3] * inv_m > 1.5 * setup.config.target_kl) return false;
  sums.actor_norm += nn::clip_by_global_norm(w.actor_total, setup.config.max_grad_norm);
  sums.critic_norm += nn::clip_by_global_norm(w.critic_total, setup.config.max_grad_norm);
  const double scale = learning_rate_scale(setup.config, state.timesteps);
  // During the warm-up the critic learns the values of the initial policy first.
  if (state.iteration >= setup.config.actor_warmup) {
    const nn::AdamConfig actor_opt{scale * setup.config.actor_learning_rate, 0.9, 0.999, setup.config.adam_epsilon};
    nn::adam_step(actor_opt, state.actor_adam[g], state.actors.net(g).parameters, w.actor_total);
  }
  const nn::AdamConfig critic_opt{scale * setup.config.critic_learning_rate, 0.9, 0.999, setup.config.adam_epsilon};
  nn::adam_step(critic_opt, state.critic_adam[g], state.critics[g].parameters, w.critic_total);
  for (std::size_t k = 0; k < losses.size(); ++k) sums.losses[k] += losses[k];
  sums.samples += static_cast<double>(m);
  ++sums.steps;
  return true;
}

// The means an update reports.
[[nodiscard]] inline UpdateStats update_stats(const Workspace& w, const UpdateSums& sums, std::uint64_t epochs) {
  UpdateStats out;
  out.explained_variance = ppo::explained_variance(w.rollout);
  out.gradient_steps = sums.steps;
  if (sums.samples > 0) {
    const auto [policy, value, entropy, kl, clipped] = sums.losses;
    out.policy_loss = policy / sums.samples;
    out.value_loss = value / sums.samples;
    out.entropy = entropy / sums.samples;
    out.approx_kl = kl / sums.samples;
    out.clip_fraction = clipped / sums.samples;
    out.actor_grad_norm = sums.actor_norm / static_cast<double>(sums.steps);
    out.critic_grad_norm = sums.critic_norm / static_cast<double>(sums.steps);
  }
  out.epochs = epochs;
  return out;
}

// Network group g's samples and training sequences (w.indices, w.sequences); updates the
// group's value normaliser with their returns, then writes their targets and advantages.
inline void prepare_group(const Setup& setup, LearnerState& state, Workspace& w, std::size_t g) {
  group_samples(w.rollout, state.actors, g, sequence_length(setup.config), w.indices, w.sequences);
  write_targets_and_advantages(w.rollout, w.indices, state.value_norm[g], setup.config.value_normalization,
                               setup.config.normalize_advantages, w.group_values);
}

}  // namespace detail

/// @brief Updates actors and critics on the rollout in `w.rollout` (see the file's
/// description); an epoch whose minibatch passes 1.5 x `target_kl` ends that network's update.
/// @param setup The run.
/// @param state The networks, optimiser moments, value normalisers and shuffling generator (updated).
/// @param w The buffers, the rollout collected (collect.hpp).
/// @param pool The threads.
/// @param out Receives the update's statistics.
/// @param stop Polled before every minibatch; true abandons the update half-done.
/// @return False if stopped.
inline bool update(const Setup& setup, LearnerState& state, Workspace& w, ThreadPool& pool, UpdateStats& out,
                   const std::function<bool()>& stop) {
  const Rollout& r = w.rollout;
  compute_gae(
      GaeInput{r.steps, r.per_step(), r.rewards, r.estimates, r.terminated, r.truncated, r.bootstrap, r.last_values},
      setup.config.gamma, setup.config.gae_lambda, w.rollout.advantages, w.rollout.returns);
  detail::UpdateSums sums;
  std::uint64_t epochs_done = 0;
  for (std::size_t g = 0; g < state.critics.size(); ++g) {
    detail::prepare_group(setup, state, w, g);
    const std::size_t M = std::min(setup.config.minibatch_size, w.indices.size()) / sequence_length(setup.config);
    bool kl_stop = false;
    std::uint64_t group_epochs = 0;
    for (std::size_t epoch = 0; epoch < setup.config.epochs && !kl_stop; ++epoch) {
      state.shuffling.shuffle(std::span<std::size_t>(w.sequences));
      for (std::size_t start = 0; start < w.sequences.size() && !kl_stop; start += M) {
        if (stop && stop()) return false;
        const std::size_t picked = std::min(M, w.sequences.size() - start);
        kl_stop = !detail::minibatch_step(setup, state, w, g,
                                          std::span<const std::size_t>(w.sequences).subspan(start, picked), pool, sums);
      }
      if (!kl_stop) ++group_epochs;
    }
    epochs_done = g == 0 ? group_epochs : std::min(epochs_done, group_epochs);
  }
  out = detail::update_stats(w, sums, epochs_done);
  return true;
}

}  // namespace decpomdp::ppo
