/// @file config.hpp
/// @brief The hyperparameters of PPO (shared by MAPPO and IPPO) as one Boost.Hana-reflected
/// struct, with named presets.
///
/// The struct is the single definition behind the command-line flags
/// (`reflect::set_field`), the saved `config.json` (`reflect::to_json`) and the table in
/// the algorithms guide (`reflect::markdown_table`, checked against the guide by a test).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <boost/hana/adapt_struct.hpp>

#include "decpomdp/nn/activation.hpp"
#include "decpomdp/reflect.hpp"

namespace decpomdp::ppo {

/// @brief PPO hyperparameters. The defaults are this library's; presets() lists others.
struct Config {
  std::size_t num_envs = 8;             ///< training environments stepped together (workers)
  std::size_t batch_size = 2048;        ///< joint environment steps per iteration, over all environments
  std::size_t minibatch_size = 512;     ///< agent samples per gradient step
  std::size_t epochs = 5;               ///< passes over each batch (SGD iterations)
  double actor_learning_rate = 5e-4;    ///< Adam step size of the actor
  double critic_learning_rate = 5e-4;   ///< Adam step size of the critic
  std::uint64_t learning_rate_decay_steps = 0;  ///< joint steps over which both step sizes fall linearly to zero (0 = constant)
  double adam_epsilon = 1e-5;           ///< Adam epsilon
  double gamma = 0.99;                  ///< discount factor
  double gae_lambda = 0.95;             ///< GAE lambda
  double clip = 0.2;                    ///< PPO ratio clip
  double value_clip = 0.2;              ///< clip of the value change (0 disables value clipping)
  double value_coef = 0.5;              ///< weight of the value loss
  double entropy_coef = 0.01;           ///< weight of the entropy bonus
  double max_grad_norm = 10.0;          ///< global-norm gradient clip per network (0 disables)
  double huber_delta = 0.0;             ///< Huber value loss with this delta (0 = squared error)
  double target_kl = 0.0;               ///< stop an iteration's epochs when approx. KL exceeds 1.5x this (0 = never)
  bool normalize_advantages = true;     ///< standardise advantages over each batch
  bool value_normalization = true;      ///< the critic predicts returns standardised by running statistics
  std::vector<std::size_t> hidden_sizes{64, 64};  ///< hidden layer widths of actor and critic
  nn::Activation activation = nn::Activation::tanh;  ///< hidden-layer nonlinearity
  bool input_norm = true;               ///< LayerNorm on the networks' inputs
  bool share_parameters = true;         ///< one actor and one critic for all agents (else one per agent)
  bool agent_id = false;                ///< shared actor (and local critic) also see a one-hot agent id
  bool critic_observation = false;      ///< a centralised critic also sees the agent's own observation
  double policy_gain = 0.01;            ///< orthogonal-init gain of the policy's output layer
  std::size_t actor_warmup = 0;         ///< first iterations in which only the critic learns (for a policy that starts trained)
  std::size_t recurrent = 0;            ///< width of a GRU in the actor before its output layer (0 = feed-forward)
  std::size_t recurrent_chunk = 16;     ///< steps per training sequence of a recurrent actor or critic (truncated backpropagation through time)
  std::size_t critic_recurrent = 0;     ///< width of a GRU in the critic before its output layer (0 = feed-forward)
  std::size_t conv_filters = 0;         ///< kernels of a convolutional encoder of the actor's observation planes (0 = none)
  std::size_t conv_kernel = 3;          ///< side of the encoder's kernels
  std::vector<std::size_t> conv_planes; ///< the planes at the observation's start: channels, height, width

  /// @brief One help line per field, in field order (the CLI's `--help` and the docs).
  static constexpr std::array<reflect::Help, 33> help{{
      {"num_envs", "training environments stepped together (workers)"},
      {"batch_size", "joint environment steps per iteration over all environments (rounded up to a multiple of num_envs)"},
      {"minibatch_size", "agent samples per gradient step"},
      {"epochs", "passes over each batch (SGD iterations)"},
      {"actor_learning_rate", "Adam step size of the actor"},
      {"critic_learning_rate", "Adam step size of the critic"},
      {"learning_rate_decay_steps", "joint environment steps over which both step sizes fall linearly from their values to zero, the factor taken at each iteration's start (0 = constant; the training budget gives the usual linear decay)"},
      {"adam_epsilon", "Adam epsilon"},
      {"gamma", "discount factor"},
      {"gae_lambda", "GAE lambda"},
      {"clip", "PPO ratio clip"},
      {"value_clip", "clip of the value change between iterations (0 disables value clipping)"},
      {"value_coef", "weight of the value loss"},
      {"entropy_coef", "weight of the entropy bonus"},
      {"max_grad_norm", "global-norm gradient clip of each network (0 disables)"},
      {"huber_delta", "Huber value loss with this delta (0 = squared error)"},
      {"target_kl", "stop an iteration's epochs once a minibatch's approximate KL exceeds 1.5 x this (0 = never)"},
      {"normalize_advantages", "standardise advantages over each batch"},
      {"value_normalization", "the critic predicts returns standardised by running statistics"},
      {"hidden_sizes", "hidden layer widths of actor and critic, comma-separated"},
      {"activation", "hidden-layer nonlinearity: tanh, relu or identity"},
      {"input_norm", "LayerNorm on the networks' inputs"},
      {"share_parameters", "one actor and one critic for all agents (false: one of each per agent)"},
      {"agent_id", "the shared actor (and a local critic) also see a one-hot agent id"},
      {"critic_observation", "a centralised critic also sees the agent's own observation"},
      {"policy_gain", "orthogonal-initialisation gain of the policy's output layer"},
      {"actor_warmup", "first iterations in which only the critic learns, the actor held (for a policy that starts trained, e.g. by imitation)"},
      {"recurrent", "width of a GRU in the actor between its hidden layers and its output layer (recurrent MAPPO / IPPO; 0 = feed-forward)"},
      {"recurrent_chunk", "steps per training sequence of a recurrent actor or critic: backpropagation through time stops at its start (1, 2, 4, ..., 64; divides the minibatch and the rollout length)"},
      {"critic_recurrent", "width of a GRU in the critic between its hidden layers and its output layer (0 = feed-forward)"},
      {"conv_filters", "kernels of a convolutional encoder of the planes at the start of the actor's observation, before its hidden layers (0 = none; nn/conv.hpp)"},
      {"conv_kernel", "side of the encoder's square kernels (stride 1, no padding)"},
      {"conv_planes", "the planes at the start of the observation, channels,height,width, channel-major and row-major (smorphi fills in its window's)"},
  }};
};

}  // namespace decpomdp::ppo

/// @cond ADAPTATION
BOOST_HANA_ADAPT_STRUCT(decpomdp::ppo::Config, num_envs, batch_size, minibatch_size, epochs, actor_learning_rate,
                        critic_learning_rate, learning_rate_decay_steps, adam_epsilon, gamma, gae_lambda, clip, value_clip, value_coef,
                        entropy_coef, max_grad_norm, huber_delta, target_kl, normalize_advantages,
                        value_normalization, hidden_sizes, activation, input_norm, share_parameters, agent_id,
                        critic_observation, policy_gain, actor_warmup, recurrent, recurrent_chunk, critic_recurrent,
                        conv_filters, conv_kernel, conv_planes);
/// @endcond

namespace decpomdp::ppo {

static_assert(reflect::help_matches<Config>(), "Config::help must list every field once, in order");

/// @brief Environment steps each environment takes per iteration: `ceil(batch_size / num_envs)`.
/// @param config The hyperparameters.
/// @return The rollout length.
[[nodiscard]] inline std::size_t rollout_length(const Config& config) {
  return (config.batch_size + config.num_envs - 1) / std::max<std::size_t>(config.num_envs, 1);
}

/// @brief The factor of both step sizes in the iteration that starts after @p timesteps
/// joint steps: `1 - timesteps / learning_rate_decay_steps`, at least 0; 1 without decay.
/// @param config The hyperparameters.
/// @param timesteps Joint environment steps collected before the iteration.
/// @return The factor, in [0, 1].
[[nodiscard]] inline double learning_rate_scale(const Config& config, std::uint64_t timesteps) noexcept {
  if (config.learning_rate_decay_steps == 0) return 1.0;
  const double done = static_cast<double>(timesteps) / static_cast<double>(config.learning_rate_decay_steps);
  return std::max(0.0, 1.0 - done);
}

/// @brief Whether the actor or the critic is recurrent.
/// @param config The hyperparameters.
/// @return True if either network has a GRU.
[[nodiscard]] inline bool has_recurrence(const Config& config) noexcept {
  return config.recurrent > 0 || config.critic_recurrent > 0;
}

/// @brief Steps per training sequence: `recurrent_chunk`, or 1 when both networks are feed-forward.
/// @param config The hyperparameters.
/// @return The sequence length.
[[nodiscard]] inline std::size_t sequence_length(const Config& config) noexcept {
  return has_recurrence(config) ? config.recurrent_chunk : 1;
}

/// @brief Checks that the hyperparameters make sense.
/// @param config The hyperparameters.
/// @throws std::invalid_argument naming the first bad field and its value.
inline void validate(const Config& config) {
  auto fail = [](std::string_view field, const std::string& rule, const auto& value) {
    throw std::invalid_argument("config: " + std::string(field) + " " + rule + " (got " + reflect::value_text(value) +
                                ")");
  };
  if (config.num_envs == 0) fail("num_envs", "must be at least 1", config.num_envs);
  if (config.batch_size == 0) fail("batch_size", "must be at least 1", config.batch_size);
  if (config.minibatch_size == 0) fail("minibatch_size", "must be at least 1", config.minibatch_size);
  if (config.epochs == 0) fail("epochs", "must be at least 1", config.epochs);
  if (!(config.actor_learning_rate > 0)) fail("actor_learning_rate", "must be positive", config.actor_learning_rate);
  if (!(config.critic_learning_rate > 0)) fail("critic_learning_rate", "must be positive", config.critic_learning_rate);
  if (!(config.adam_epsilon > 0)) fail("adam_epsilon", "must be positive", config.adam_epsilon);
  if (!(config.gamma >= 0 && config.gamma <= 1)) fail("gamma", "must be in [0, 1]", config.gamma);
  if (!(config.gae_lambda >= 0 && config.gae_lambda <= 1)) fail("gae_lambda", "must be in [0, 1]", config.gae_lambda);
  if (!(config.clip > 0)) fail("clip", "must be positive", config.clip);
  if (!(config.value_clip >= 0)) fail("value_clip", "must not be negative", config.value_clip);
  if (!(config.value_coef >= 0)) fail("value_coef", "must not be negative", config.value_coef);
  if (!(config.entropy_coef >= 0)) fail("entropy_coef", "must not be negative", config.entropy_coef);
  if (!(config.max_grad_norm >= 0)) fail("max_grad_norm", "must not be negative", config.max_grad_norm);
  if (!(config.huber_delta >= 0)) fail("huber_delta", "must not be negative", config.huber_delta);
  if (!(config.target_kl >= 0)) fail("target_kl", "must not be negative", config.target_kl);
  for (std::size_t h : config.hidden_sizes) {
    if (h == 0) fail("hidden_sizes", "must hold positive widths", config.hidden_sizes);
  }
  if (!(config.policy_gain > 0)) fail("policy_gain", "must be positive", config.policy_gain);
  if (config.conv_filters > 0) {
    if (config.conv_kernel == 0) fail("conv_kernel", "must be at least 1", config.conv_kernel);
    const auto& p = config.conv_planes;
    if (p.size() != 3 || std::find(p.begin(), p.end(), 0U) != p.end()) {
      fail("conv_planes", "must be three positive sizes, channels,height,width, for conv_filters", p);
    }
  }
  const std::size_t chunk = config.recurrent_chunk;
  if (chunk == 0 || chunk > 64 || (chunk & (chunk - 1)) != 0) fail("recurrent_chunk", "must be 1, 2, 4, 8, 16, 32 or 64", chunk);
  if (config.recurrent > 0 || config.critic_recurrent > 0) {
    if (config.minibatch_size % chunk != 0) fail("minibatch_size", "must be a multiple of recurrent_chunk", config.minibatch_size);
    if (rollout_length(config) % chunk != 0) {
      fail("batch_size", "must give a rollout length per environment (batch_size / num_envs) that is a multiple of recurrent_chunk",
           config.batch_size);
    }
  }
}

/// @brief The hyperparameters of Table II of the Smorphi coverage paper: learning rate
/// 1e-5, batch 4096, minibatch 128, lambda 0.95, 30 SGD iterations, value coefficient
/// 0.5, entropy 0.01, clip 0.2, 10 workers. Fields the table does not list keep this
/// library's defaults. With 10 environments the batch is 410 steps each (4100 in all).
/// @return The preset.
[[nodiscard]] inline Config paper_table2() {
  Config c;
  c.num_envs = 10;
  c.batch_size = 4096;
  c.minibatch_size = 128;
  c.epochs = 30;
  c.actor_learning_rate = 1e-5;
  c.critic_learning_rate = 1e-5;
  c.gae_lambda = 0.95;
  c.value_coef = 0.5;
  c.entropy_coef = 0.01;
  c.clip = 0.2;
  return c;
}

/// @brief The names that preset() accepts.
/// @return "default" and "paper_table2".
[[nodiscard]] constexpr std::array<std::string_view, 2> preset_names() { return {"default", "paper_table2"}; }

/// @brief A named preset.
/// @param name One of preset_names().
/// @return Its hyperparameters.
/// @throws std::invalid_argument for an unknown name, listing the known ones.
[[nodiscard]] inline Config preset(std::string_view name) {
  if (name == "default") return Config{};
  if (name == "paper_table2") return paper_table2();
  std::string known;
  for (std::string_view n : preset_names()) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown preset '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace decpomdp::ppo
