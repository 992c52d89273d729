/// @file adam.hpp
/// @brief The Adam optimiser (Kingma and Ba) and global-norm gradient clipping on flat
/// parameter vectors.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "decpomdp/nn/gemm.hpp"
#include "decpomdp/nn/instances.hpp"

namespace decpomdp::nn {

/// @brief Adam's settings.
struct AdamConfig {
  double learning_rate = 3e-4;  ///< step size
  double beta1 = 0.9;           ///< decay of the first moment
  double beta2 = 0.999;         ///< decay of the second moment
  double epsilon = 1e-8;        ///< added to the root of the second moment
};

/// @brief Adam's per-parameter state.
/// @tparam Scalar float or double.
template <class Scalar>
struct AdamState {
  Vector<Scalar> first_moment;   ///< m, the running mean of gradients
  Vector<Scalar> second_moment;  ///< v, the running mean of squared gradients
  std::uint64_t steps = 0;       ///< updates taken (t)

  AdamState() = default;
  /// @brief Zero moments for @p parameters parameters.
  /// @param parameters The length of the parameter vector.
  explicit AdamState(Eigen::Index parameters)
      : first_moment(Vector<Scalar>::Zero(parameters)), second_moment(Vector<Scalar>::Zero(parameters)) {}
};

/// @brief One Adam update, as PyTorch's `torch.optim.Adam` computes it:
/// `m = b1 m + (1 - b1) g`, `v = b2 v + (1 - b2) g^2`,
/// `p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)`.
/// @tparam Scalar float or double.
/// @param config The settings.
/// @param state The moments and step count (updated).
/// @param parameters The parameters (updated).
/// @param gradient The gradient of the loss.
/// @throws std::invalid_argument if the lengths differ.
template <class Scalar>
void adam_step(const AdamConfig& config, AdamState<Scalar>& state, Vector<Scalar>& parameters,
               const Vector<Scalar>& gradient) {
  if (gradient.size() != parameters.size() || state.first_moment.size() != parameters.size() ||
      state.second_moment.size() != parameters.size()) {
    throw std::invalid_argument("nn::adam_step: " + std::to_string(parameters.size()) + " parameters, " +
                                std::to_string(gradient.size()) + " gradients, " +
                                std::to_string(state.first_moment.size()) + " moments");
  }
  ++state.steps;
  const double t = static_cast<double>(state.steps);
  const double correction1 = 1.0 - std::pow(config.beta1, t);
  const double correction2 = 1.0 - std::pow(config.beta2, t);
  const auto b1 = static_cast<Scalar>(config.beta1);
  const auto b2 = static_cast<Scalar>(config.beta2);
  const auto step = static_cast<Scalar>(config.learning_rate / correction1);
  const auto root2 = static_cast<Scalar>(std::sqrt(correction2));
  const auto eps = static_cast<Scalar>(config.epsilon);
  state.first_moment.array() = b1 * state.first_moment.array() + (Scalar(1) - b1) * gradient.array();
  state.second_moment.array() = b2 * state.second_moment.array() + (Scalar(1) - b2) * gradient.array().square();
  parameters.array() -= step * state.first_moment.array() / (state.second_moment.array().sqrt() / root2 + eps);
}

/// @brief The Euclidean norm of a gradient, summed in double in a fixed order.
/// @tparam Scalar float or double.
/// @param gradient The gradient.
/// @return Its norm.
template <class Scalar>
[[nodiscard]] double global_norm(const Vector<Scalar>& gradient) {
  // Four running sums (a fixed order, so the result never depends on alignment) keep the
  // additions independent enough to run at one element per cycle.
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  const Eigen::Index n = gradient.size();
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) {
    for (int k = 0; k < 4; ++k) {
      const auto g = static_cast<double>(gradient[i + k]);
      sum[k] += g * g;
    }
  }
  for (; i < n; ++i) sum[0] += static_cast<double>(gradient[i]) * static_cast<double>(gradient[i]);
  return std::sqrt((sum[0] + sum[1]) + (sum[2] + sum[3]));
}

/// @brief Scales a gradient down so that its norm is at most @p max_norm (PyTorch's
/// `clip_grad_norm_`: factor `max_norm / (norm + 1e-6)` when the norm exceeds it).
/// @tparam Scalar float or double.
/// @param gradient The gradient (scaled in place).
/// @param max_norm The largest allowed norm; 0 or less disables clipping.
/// @return The norm before clipping.
template <class Scalar>
double clip_by_global_norm(Vector<Scalar>& gradient, double max_norm) {
  const double norm = global_norm(gradient);
  if (max_norm > 0.0 && norm > max_norm) gradient *= static_cast<Scalar>(max_norm / (norm + 1e-6));
  return norm;
}

#ifdef DECPOMDP_NN_FLOAT_INSTANCE
DECPOMDP_NN_FLOAT_INSTANCE void adam_step<float>(const AdamConfig&, AdamState<float>&, Vector<float>&, const Vector<float>&);
DECPOMDP_NN_FLOAT_INSTANCE double global_norm<float>(const Vector<float>&);
DECPOMDP_NN_FLOAT_INSTANCE double clip_by_global_norm<float>(Vector<float>&, double);
#endif

}  // namespace decpomdp::nn
