/// @file rollout.hpp
/// @brief The rollout buffer (one iteration's samples) and the minibatch buffer (the
/// samples of one gradient step), each allocated once.
///
/// Sample `s = (t * agents + a) * envs + e` is agent a of environment e at step t, so the
/// samples of one step are contiguous, and within a step each agent's samples are too (a
/// network per agent then evaluates one contiguous block). Per-sample arrays and the
/// columns of the input matrices use this index.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "decpomdp/nn/gemm.hpp"

namespace decpomdp::ppo {

/// @brief One iteration's experience.
struct Rollout {
  std::size_t steps = 0;   ///< T, steps per environment
  std::size_t envs = 0;    ///< E
  std::size_t agents = 0;  ///< A
  std::size_t width = 0;   ///< action width K

  nn::Matrix<float> actor_inputs;    ///< actor input per sample (column)
  nn::Matrix<float> critic_inputs;   ///< critic input per sample (column)
  std::vector<std::uint8_t> masks;   ///< K flags per sample (the effective mask)
  std::vector<int> actions;          ///< action taken
  std::vector<float> log_probs;      ///< log pi_old(action)
  std::vector<float> values;         ///< the critic's raw (normalised-scale) output
  std::vector<float> estimates;      ///< the value on the return scale
  std::vector<float> rewards;        ///< reward received
  std::vector<std::uint8_t> terminated;  ///< the step ended the episode in a terminal state
  std::vector<std::uint8_t> truncated;   ///< the step cut the episode off
  std::vector<float> bootstrap;      ///< V(final state) on the return scale where truncated
  std::vector<float> last_values;    ///< V(s_T) per stream `a * envs + e`, return scale
  std::vector<float> advantages;     ///< GAE advantages (normalised per network when configured)
  std::vector<float> returns;        ///< advantage + estimate
  std::vector<float> targets;        ///< returns on the critic's (normalised) scale
  nn::Matrix<float> memory;          ///< recurrent actors: the state entering each sample's step
  nn::Matrix<float> critic_memory;   ///< recurrent critics: the state entering each sample's step
  std::vector<std::uint8_t> starts;  ///< recurrent networks: the sample's step starts an episode

  /// @brief Samples per step.
  /// @return agents x envs.
  [[nodiscard]] std::size_t per_step() const noexcept { return agents * envs; }
  /// @brief Samples in all.
  /// @return steps x agents x envs.
  [[nodiscard]] std::size_t size() const noexcept { return steps * per_step(); }
  /// @brief The index of a sample.
  /// @param t Step.
  /// @param a Agent.
  /// @param e Environment.
  /// @return `(t * agents + a) * envs + e`.
  [[nodiscard]] std::size_t index(std::size_t t, std::size_t a, std::size_t e) const noexcept {
    return (t * agents + a) * envs + e;
  }

  /// @brief Allocates every buffer.
  /// @param steps_ T.
  /// @param envs_ E.
  /// @param agents_ A.
  /// @param width_ K.
  /// @param actor_input Rows of actor_inputs.
  /// @param critic_input Rows of critic_inputs.
  /// @param recurrent Rows of memory (0 for a feed-forward actor).
  /// @param critic_recurrent Rows of critic_memory (0 for a feed-forward critic).
  void allocate(std::size_t steps_, std::size_t envs_, std::size_t agents_, std::size_t width_,
                std::size_t actor_input, std::size_t critic_input, std::size_t recurrent,
                std::size_t critic_recurrent) {
    steps = steps_;
    envs = envs_;
    agents = agents_;
    width = width_;
    const std::size_t n = size();
    actor_inputs.resize(static_cast<Eigen::Index>(actor_input), static_cast<Eigen::Index>(n));
    critic_inputs.resize(static_cast<Eigen::Index>(critic_input), static_cast<Eigen::Index>(n));
    masks.assign(n * width, 0);
    actions.assign(n, 0);
    for (auto* v : {&log_probs, &values, &estimates, &rewards, &bootstrap, &advantages, &returns, &targets}) {
      v->assign(n, 0.0f);
    }
    terminated.assign(n, 0);
    truncated.assign(n, 0);
    last_values.assign(per_step(), 0.0f);
    memory.resize(static_cast<Eigen::Index>(recurrent), recurrent > 0 ? static_cast<Eigen::Index>(n) : 0);
    critic_memory.resize(static_cast<Eigen::Index>(critic_recurrent),
                         critic_recurrent > 0 ? static_cast<Eigen::Index>(n) : 0);
    starts.assign(recurrent > 0 || critic_recurrent > 0 ? n : 0, 0);
  }
};

/// @brief The samples of one minibatch, copied out of the Rollout in the order the
/// gradient shards read them (gather_sequences() in batches.hpp).
struct Minibatch {
  nn::Matrix<float> actor_inputs;      ///< actor input per column
  nn::Matrix<float> critic_inputs;     ///< critic input per column
  std::vector<std::uint8_t> masks;     ///< K flags per column
  std::vector<int> actions;            ///< action taken
  std::vector<float> old_log_probs;    ///< log pi_old(action)
  std::vector<float> advantages;       ///< advantage (normalised when configured)
  std::vector<float> targets;          ///< value target on the critic's scale
  std::vector<float> old_values;       ///< the critic's output when the sample was collected
  nn::Matrix<float> memory;            ///< recurrent actors: the state entering each sequence
  nn::Matrix<float> critic_memory;     ///< recurrent critics: the state entering each sequence
  std::vector<std::uint8_t> starts;    ///< recurrent networks: the column's step starts an episode

  /// @brief Allocates every buffer for minibatches of up to @p columns samples.
  /// @param columns Most samples per minibatch.
  /// @param width Action width K.
  /// @param actor_input Rows of actor_inputs.
  /// @param critic_input Rows of critic_inputs.
  /// @param recurrent Rows of memory (0 for a feed-forward actor).
  /// @param critic_recurrent Rows of critic_memory (0 for a feed-forward critic).
  void allocate(std::size_t columns, std::size_t width, std::size_t actor_input, std::size_t critic_input,
                std::size_t recurrent, std::size_t critic_recurrent) {
    const auto n = static_cast<Eigen::Index>(columns);
    actor_inputs.resize(static_cast<Eigen::Index>(actor_input), n);
    critic_inputs.resize(static_cast<Eigen::Index>(critic_input), n);
    masks.assign(columns * width, 0);
    for (auto* v : {&old_log_probs, &advantages, &targets, &old_values}) v->assign(columns, 0.0f);
    actions.assign(columns, 0);
    memory.resize(static_cast<Eigen::Index>(recurrent), recurrent > 0 ? n : 0);
    critic_memory.resize(static_cast<Eigen::Index>(critic_recurrent), critic_recurrent > 0 ? n : 0);
    starts.assign(recurrent > 0 || critic_recurrent > 0 ? columns : 0, 0);
  }
};

}  // namespace decpomdp::ppo
