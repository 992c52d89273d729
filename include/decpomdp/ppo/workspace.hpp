/// @file ppo/workspace.hpp
/// @brief What PPO's operations (collect.hpp, update.hpp) read and write besides the
/// LearnerState: the run's fixed setup (spaces, hyperparameters, processes) and the buffers
/// an iteration reuses (the rollout, the minibatch, per-thread scratch), which are sized on
/// the first iteration and never checkpointed.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "decpomdp/distributed/group.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/ppo/config.hpp"
#include "decpomdp/ppo/critic.hpp"
#include "decpomdp/ppo/learner_state.hpp"
#include "decpomdp/ppo/rollout.hpp"
#include "decpomdp/ppo/spaces.hpp"

namespace decpomdp::ppo {

/// @brief Columns per inference chunk and samples per gradient shard. Fixed, so that how
/// the work is cut (and so every sum's order) does not depend on the thread count.
inline constexpr std::size_t chunk = 64;

/// @brief What a run fixes for all its iterations.
struct Setup {
  const Spaces& spaces;       ///< the environment's spaces
  const Config& config;       ///< the hyperparameters
  distributed::Group& group;  ///< the processes the work is spread over (solo: one)
};

/// @brief Per-thread buffers: one forward/backward of a chunk, and its gradient and statistics.
struct Scratch {
  nn::MlpWorkspace<float> actor;   ///< the actor's forward/backward buffers
  nn::MlpWorkspace<float> critic;  ///< the critic's forward/backward buffers
  nn::Vector<float> actor_grad;    ///< a shard's actor gradient
  nn::Vector<float> critic_grad;   ///< a shard's critic gradient
  std::vector<float> log_probs;    ///< one sample's action log-probabilities
  double policy_loss = 0.0;        ///< a shard's summed clipped-surrogate loss
  double value_loss = 0.0;         ///< its summed value loss
  double entropy = 0.0;            ///< its summed policy entropy
  double kl = 0.0;                 ///< its summed approximate KL divergence
  double clipped = 0.0;            ///< its samples whose ratio was clipped
};

/// @brief A contiguous run of columns within one step that one network evaluates.
struct Task {
  std::size_t group = 0;  ///< the network group
  std::size_t begin = 0;  ///< the first column of the step
  std::size_t count = 0;  ///< columns
};

/// @brief The buffers of an iteration.
struct Workspace {
  Rollout rollout;                           ///< the iteration's samples
  std::vector<Task> tasks;                   ///< one step's inference chunks
  std::vector<Scratch> scratch;              ///< one per thread
  nn::Matrix<float> step_logits;             ///< the actors' outputs of one step
  nn::Matrix<float> staging;                 ///< critic inputs of bootstrapped columns
  std::vector<float> staging_values;         ///< their values (return scale)
  std::vector<std::size_t> staging_columns;  ///< which columns of the step they are
  nn::Matrix<float> staging_memory;          ///< a recurrent critic's states entering them
  std::vector<std::uint8_t> staging_starts;  ///< whether they start an episode
  std::vector<int> joint_actions;            ///< one step's actions, environment-major
  std::vector<float> log_probs;              ///< one column's action log-probabilities
  std::vector<std::size_t> indices;          ///< one network group's samples
  std::vector<std::size_t> sequences;        ///< their training sequences' first samples
  std::vector<float> group_values;           ///< their returns
  Minibatch minibatch;                       ///< one gradient step's samples
  nn::Vector<float> actor_total;             ///< a minibatch's actor gradient
  nn::Vector<float> critic_total;            ///< a minibatch's critic gradient
  std::vector<float> shard_records;          ///< spread: this process's shards of a minibatch
  std::vector<float> partial;                ///< spread: a sum of shards passed between processes
  std::vector<std::size_t> column_bounds;    ///< spread: each process's first inference column
};

/// @brief Sizes @p w for a run on its first iteration (the thread count is known then),
/// and adds scratch when more threads come; otherwise leaves it as it is.
/// @tparam Critic What the critic reads.
/// @param setup The run.
/// @param state The networks (their sizes).
/// @param w The buffers.
/// @param threads Threads that will use scratch.
template <CriticInput Critic>
void prepare_workspace(const Setup& setup, const LearnerState& state, Workspace& w, std::size_t threads) {
  const Config& c = setup.config;
  const std::size_t width = setup.spaces.action_width;
  if (w.rollout.size() == 0) {
    const std::size_t envs = c.num_envs;
    const std::size_t critic_in = Critic::input_size(setup.spaces, c);
    w.rollout.allocate(rollout_length(c), envs, setup.spaces.agents, width, state.actors.input_size(), critic_in,
                       c.recurrent, c.critic_recurrent);
    const std::size_t per_step = w.rollout.per_step();
    w.step_logits.resize(static_cast<Eigen::Index>(width), static_cast<Eigen::Index>(per_step));
    w.staging.resize(static_cast<Eigen::Index>(critic_in), static_cast<Eigen::Index>(per_step));
    w.staging_values.assign(per_step, 0.0f);
    w.staging_columns.reserve(per_step);
    w.joint_actions.assign(per_step, 0);
    w.indices.reserve(w.rollout.size());
    w.sequences.reserve(w.rollout.size());
    w.minibatch.allocate(std::min(c.minibatch_size, w.rollout.size()), width, state.actors.input_size(), critic_in,
                         c.recurrent, c.critic_recurrent);
    w.staging_memory.resize(static_cast<Eigen::Index>(c.critic_recurrent), static_cast<Eigen::Index>(chunk));
    w.staging_starts.assign(chunk, 0);
    w.actor_total = nn::Vector<float>::Zero(state.actors.net(0).parameters.size());
    w.critic_total = nn::Vector<float>::Zero(state.critics[0].parameters.size());
    w.log_probs.assign(width, 0.0f);
    w.group_values.reserve(w.rollout.size());
    // The inference tasks of one step: each network's columns in chunks.
    for (std::size_t g = 0; g < state.critics.size(); ++g) {
      const std::size_t first = c.share_parameters ? 0 : g * envs;
      const std::size_t count = c.share_parameters ? per_step : envs;
      for (std::size_t b = 0; b < count; b += chunk) w.tasks.push_back({g, first + b, std::min(chunk, count - b)});
    }
  }
  if (w.scratch.size() < threads) {
    w.scratch.resize(threads);
    for (Scratch& s : w.scratch) {
      if (s.actor.capacity != 0) continue;
      s.actor.resize(state.actors.net(0).spec, chunk);
      s.critic.resize(state.critics[0].spec, chunk);
      s.actor_grad = nn::Vector<float>::Zero(w.actor_total.size());
      s.critic_grad = nn::Vector<float>::Zero(w.critic_total.size());
      s.log_probs.assign(width, 0.0f);
    }
  }
}

}  // namespace decpomdp::ppo
