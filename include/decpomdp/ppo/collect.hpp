/// @file ppo/collect.hpp
/// @brief PPO's collection, a function of the LearnerState and the Workspace
/// (workspace.hpp): `rollout_length(config)` steps of every environment with the actors'
/// sampled actions, each step's network inputs, masks, values and rewards written into the
/// rollout, truncated episodes bootstrapped from their final observations, and the last
/// values for GAE.
///
/// Inference runs in chunks of `ppo::chunk` columns (Workspace::tasks), spread over the
/// threads and, spread over processes, over the processes (each evaluates its block of
/// chunks, and every process receives all outputs); actions are drawn from the
/// LearnerState's sampling generator in column order, so a run does not depend on either.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>

#include "decpomdp/concepts.hpp"
#include "decpomdp/distributed/group.hpp"
#include "decpomdp/episodes.hpp"
#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/ppo/critic.hpp"
#include "decpomdp/ppo/learner_state.hpp"
#include "decpomdp/ppo/workspace.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp::ppo {

namespace detail {

template <CriticInput Critic, Environment E>
void check_envs(const Setup& setup, const VectorEnv<E>& envs) {
  if (envs.num_envs() != setup.config.num_envs || envs.num_agents() != setup.spaces.agents ||
      envs.observation_size() != setup.spaces.observation_size || envs.state_size() != setup.spaces.state_size ||
      envs.max_action_count() != setup.spaces.action_width) {
    throw std::invalid_argument("PPO: the VectorEnv has " + std::to_string(envs.num_envs()) + " environments of " +
                                std::to_string(envs.num_agents()) + " agents; the learner expects config.num_envs = " +
                                std::to_string(setup.config.num_envs) + " environments with spaces " +
                                to_json(setup.spaces).dump());
  }
  if (Critic::uses_state && setup.spaces.state_size > 0 && envs.states().empty()) {
    throw std::invalid_argument("PPO: the critic reads global states; build the VectorEnv with write_states");
  }
}

// Writes a chunk of one step's columns into the rollout: the networks' inputs, the masks,
// and for recurrent networks the states entering the step and the episode starts (spread,
// every process writes every chunk from the shared observations).
template <CriticInput Critic>
void write_task_inputs(const Setup& setup, const LearnerState& state, Workspace& w, const Task& task, std::size_t base,
                       std::span<const float> obs, std::span<const float> states,
                       std::span<const std::uint8_t> env_masks) {
  const std::size_t E = w.rollout.envs, A = w.rollout.agents, O = setup.spaces.observation_size,
                    S = setup.spaces.state_size, K = w.rollout.width;
  for (std::size_t c = task.begin; c < task.begin + task.count; ++c) {
    const std::size_t a = c / E, e = c % E, row = e * A + a, col = base + c;
    const auto observation = obs.subspan(row * O, O);
    const auto global_state = Critic::uses_state ? states.subspan(e * S, S) : std::span<const float>{};
    state.actors.write_input(observation, a, w.rollout.actor_inputs.col(static_cast<Eigen::Index>(col)).data());
    Critic::write(observation, global_state, a, setup.spaces, setup.config,
                  w.rollout.critic_inputs.col(static_cast<Eigen::Index>(col)).data());
    state.actors.effective_mask(a, env_masks.subspan(row * K, K),
                                std::span<std::uint8_t>(w.rollout.masks).subspan(col * K, K));
  }
  if (!has_recurrence(setup.config)) return;
  const auto first = static_cast<Eigen::Index>(base + task.begin), from = static_cast<Eigen::Index>(task.begin);
  const auto n = static_cast<Eigen::Index>(task.count);
  std::copy_n(state.memory.starting.begin() + from, n, w.rollout.starts.begin() + first);
  if (setup.config.recurrent > 0) w.rollout.memory.middleCols(first, n) = state.memory.actor.middleCols(from, n);
  if (setup.config.critic_recurrent > 0)
    w.rollout.critic_memory.middleCols(first, n) = state.memory.critic.middleCols(from, n);
}

// A chunk's episode starts are used: its next step continues the episodes.
inline void clear_starts(const Setup& setup, LearnerState& state, const Task& task) {
  if (has_recurrence(setup.config))
    std::fill_n(state.memory.starting.begin() + static_cast<std::ptrdiff_t>(task.begin), task.count, std::uint8_t{0});
}

// Writes a chunk of one step's columns (write_task_inputs()) and evaluates actor and critic.
template <CriticInput Critic>
void infer_task(const Setup& setup, LearnerState& state, Workspace& w, const Task& task, std::size_t base,
                std::span<const float> obs, std::span<const float> states, std::span<const std::uint8_t> env_masks,
                Scratch& s) {
  write_task_inputs<Critic>(setup, state, w, task, base, obs, states, env_masks);
  const auto first = static_cast<Eigen::Index>(base + task.begin);
  const auto n = static_cast<Eigen::Index>(task.count);
  const auto columns = [&](nn::Matrix<float>& m) { return m.middleCols(static_cast<Eigen::Index>(task.begin), n); };
  const auto starting = has_recurrence(setup.config)
                            ? std::span<std::uint8_t>(state.memory.starting).subspan(task.begin, task.count)
                            : std::span<std::uint8_t>{};
  // A recurrent network reads its state of each column (recorded by write_task_inputs())
  // and its new state replaces it.
  const auto run = [&](const nn::Mlp<float>& net, nn::MlpWorkspace<float>& ws, const auto& inputs,
                       nn::Matrix<float>& memory) {
    if (net.spec.recurrent == 0) return nn::forward(net, inputs, ws);
    const auto out = nn::forward(net, inputs, ws, columns(memory), starting);
    columns(memory) = ws.gru.outputs.leftCols(n);
    return out;
  };
  w.step_logits.middleCols(static_cast<Eigen::Index>(task.begin), n) =
      run(state.actors.net(task.group), s.actor, w.rollout.actor_inputs.middleCols(first, n), state.memory.actor);
  const auto v =
      run(state.critics[task.group], s.critic, w.rollout.critic_inputs.middleCols(first, n), state.memory.critic);
  clear_starts(setup, state, task);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto col = static_cast<std::size_t>(first + j);
    w.rollout.values[col] = v(0, j);
    w.rollout.estimates[col] = static_cast<float>(state.value_norm[task.group].denormalize(v(0, j)));
  }
}

// Values (return scale) of the given columns of one step, with critic inputs written
// from @p obs / @p states rows; used for truncation bootstraps (@p continuing: the final
// observation continues its episode) and the last values. A recurrent critic runs one step
// from its current state and keeps it.
template <CriticInput Critic>
void stage_values(const Setup& setup, const LearnerState& state, Workspace& w, std::span<const std::size_t> columns,
                  std::span<const float> obs, std::span<const float> states, bool continuing, Scratch& s) {
  const std::size_t E = w.rollout.envs, A = w.rollout.agents, O = setup.spaces.observation_size,
                    S = setup.spaces.state_size;
  for (std::size_t p = 0; p < columns.size(); ++p) {
    const std::size_t a = columns[p] / E, e = columns[p] % E, row = e * A + a;
    const auto global_state = Critic::uses_state ? states.subspan(e * S, S) : std::span<const float>{};
    Critic::write(obs.subspan(row * O, O), global_state, a, setup.spaces, setup.config,
                  w.staging.col(static_cast<Eigen::Index>(p)).data());
  }
  // Runs of one group, in chunks (the columns are in step order, so a group's are contiguous).
  for (std::size_t p = 0; p < columns.size();) {
    const std::size_t g = state.actors.group_of(columns[p] / E);
    std::size_t q = p;
    while (q < columns.size() && q - p < chunk && state.actors.group_of(columns[q] / E) == g) ++q;
    const auto inputs = w.staging.middleCols(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(q - p));
    const auto v = [&] {
      if (setup.config.critic_recurrent == 0) return nn::forward(state.critics[g], inputs, s.critic);
      for (std::size_t i = p; i < q; ++i) {
        w.staging_memory.col(static_cast<Eigen::Index>(i - p)) =
            state.memory.critic.col(static_cast<Eigen::Index>(columns[i]));
        w.staging_starts[i - p] = continuing ? 0 : state.memory.starting[columns[i]];
      }
      return nn::forward(state.critics[g], inputs, s.critic,
                         w.staging_memory.leftCols(static_cast<Eigen::Index>(q - p)),
                         std::span<const std::uint8_t>(w.staging_starts).first(q - p));
    }();
    for (std::size_t i = p; i < q; ++i) {
      w.staging_values[i] = static_cast<float>(state.value_norm[g].denormalize(v(0, static_cast<Eigen::Index>(i - p))));
    }
    p = q;
  }
}

// Spread: every process receives the networks' outputs for every column of this step (the
// chunks of each process's block of w.tasks, contiguous in column order); the inputs each
// process wrote itself.
inline void share_inference(const Setup& setup, LearnerState& state, Workspace& w, std::size_t base) {
  if (!setup.group.spread()) return;
  const std::size_t ranks = setup.group.size(), R = w.rollout.per_step();
  w.column_bounds.assign(ranks + 1, R);
  for (std::size_t r = 0; r < ranks; ++r) {
    const std::size_t t = distributed::block_of(w.tasks.size(), r, ranks).begin;
    if (t < w.tasks.size()) w.column_bounds[r] = w.tasks[t].begin;
  }
  const auto share_columns = [&](nn::Matrix<float>& m) {
    if (m.size() == 0) return;
    const auto rows = static_cast<std::size_t>(m.rows());
    setup.group.gather_ranges(std::span<float>(m.data(), R * rows), w.column_bounds, rows);
  };
  share_columns(w.step_logits);
  share_columns(state.memory.actor);
  share_columns(state.memory.critic);
  setup.group.gather_ranges(std::span<float>(w.rollout.values).subspan(base), w.column_bounds, 1);
  setup.group.gather_ranges(std::span<float>(w.rollout.estimates).subspan(base), w.column_bounds, 1);
}

}  // namespace detail

/// @brief Collects one iteration's rollout into `w.rollout` (see the file's description);
/// the environments' episodes continue from where they are, and the recurrent networks'
/// training states in @p state carry on with them.
/// @tparam Critic What the critic reads.
/// @tparam E The environment type.
/// @param setup The run.
/// @param state The networks, the sampling generator and the recurrent states (updated).
/// @param w The buffers (sized on first use).
/// @param envs `config.num_envs` environments of the setup's spaces (global states written
/// if the critic reads them).
/// @param pool The threads.
/// @param episodes Receives every episode that ends.
/// @param stop Polled before every step; true abandons the rollout half-done.
/// @return False if stopped.
/// @throws std::invalid_argument if @p envs do not fit the setup.
template <CriticInput Critic, Environment E>
bool collect(const Setup& setup, LearnerState& state, Workspace& w, VectorEnv<E>& envs, ThreadPool& pool,
             EpisodeAccumulator& episodes, const std::function<bool()>& stop) {
  detail::check_envs<Critic>(setup, envs);
  prepare_workspace<Critic>(setup, state, w, pool.size());
  const std::size_t T = w.rollout.steps, En = w.rollout.envs, A = w.rollout.agents, K = w.rollout.width;
  const std::size_t R = w.rollout.per_step();
  for (std::size_t t = 0; t < T; ++t) {
    if (stop && stop()) return false;
    const std::size_t base = t * R;
    const auto obs = envs.observations();
    const auto states = envs.states();
    const auto env_masks = envs.action_masks();
    const distributed::Block mine = setup.group.block(w.tasks.size());
    pool.for_each_chunk(w.tasks.size(), [&](std::size_t b, std::size_t e, std::size_t thread) {
      for (std::size_t i = b; i < e; ++i) {
        if (mine.contains(i)) {
          detail::infer_task<Critic>(setup, state, w, w.tasks[i], base, obs, states, env_masks, w.scratch[thread]);
        } else {  // another process evaluates it
          detail::write_task_inputs<Critic>(setup, state, w, w.tasks[i], base, obs, states, env_masks);
          detail::clear_starts(setup, state, w.tasks[i]);
        }
      }
    });
    detail::share_inference(setup, state, w, base);
    for (std::size_t c = 0; c < R; ++c) {
      const std::size_t col = base + c;
      const std::span<const std::uint8_t> mask(w.rollout.masks.data() + col * K, K);
      nn::masked_log_softmax<float>(std::span<const float>(w.step_logits.col(static_cast<Eigen::Index>(c)).data(), K),
                                    mask, w.log_probs);
      const int action = nn::sample<float>(w.log_probs, mask, state.sampling);
      w.rollout.actions[col] = action;
      w.rollout.log_probs[col] = w.log_probs[static_cast<std::size_t>(action)];
      w.joint_actions[(c % En) * A + c / En] = action;
    }
    envs.step(w.joint_actions);
    const auto rewards = envs.rewards();
    const auto outcomes = envs.outcomes();
    w.staging_columns.clear();
    for (std::size_t c = 0; c < R; ++c) {
      const std::size_t a = c / En, e = c % En, col = base + c;
      w.rollout.rewards[col] = rewards[e * A + a];
      w.rollout.terminated[col] = outcomes[e].terminated ? 1 : 0;
      w.rollout.truncated[col] = outcomes[e].truncated && !outcomes[e].terminated ? 1 : 0;
      w.rollout.bootstrap[col] = 0.0f;
      if (w.rollout.truncated[col] != 0) w.staging_columns.push_back(c);
      if (!state.memory.starting.empty() && outcomes[e].done()) state.memory.starting[c] = 1;
    }
    if (!w.staging_columns.empty()) {
      detail::stage_values<Critic>(setup, state, w, w.staging_columns, envs.final_observations(), envs.final_states(),
                                   /*continuing=*/true, w.scratch[0]);
      for (std::size_t p = 0; p < w.staging_columns.size(); ++p)
        w.rollout.bootstrap[base + w.staging_columns[p]] = w.staging_values[p];
    }
    for (std::size_t e = 0; e < En; ++e) {
      if (outcomes[e].done()) episodes.add(envs.episode(e));
    }
  }
  w.staging_columns.clear();
  for (std::size_t c = 0; c < R; ++c) w.staging_columns.push_back(c);
  detail::stage_values<Critic>(setup, state, w, w.staging_columns, envs.observations(), envs.states(),
                               /*continuing=*/false, w.scratch[0]);
  std::copy(w.staging_values.begin(), w.staging_values.begin() + static_cast<std::ptrdiff_t>(R),
            w.rollout.last_values.begin());
  return true;
}

}  // namespace decpomdp::ppo
