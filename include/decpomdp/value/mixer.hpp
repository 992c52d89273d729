/// @file mixer.hpp
/// @brief The mixing networks of value decomposition: VDN's sum of the agents' utilities
/// (Sunehag et al. 2018) and QMIX's monotonic mixing network whose weights hypernetworks
/// compute from the global state (Rashid et al. 2018).
///
/// QMIX, for agent utilities q (one per agent) and global state s:
///
///     h     = elu(|W1(s)|^T q + b1(s))            W1(s): agents x embed, b1(s): embed
///     Q_tot = |w2(s)|^T h + V(s)                  w2(s): embed, V(s): a scalar
///
/// W1 and w2 come from two-layer hypernetworks (ReLU hidden layer), b1 from a linear one and
/// V from a two-layer network with `embed` hidden units, as in the paper's code. The
/// absolute values make every dQ_tot/dq_a non-negative, so the greedy joint action is each
/// agent's greedy action. The mixer's gradients (mix_backward) are with respect to the agent
/// utilities and the hypernetworks' parameters; the state is an input, not learned.
#pragma once

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::value {

/// @brief How the agents' utilities combine into the team's value.
enum class Mixing {
  vdn,   ///< Q_tot = sum of the utilities
  qmix,  ///< the monotonic mixing network on the global state
};

/// @brief The shape of a mixer.
struct MixerSpec {
  Mixing mixing = Mixing::qmix;      ///< VDN or QMIX
  std::size_t agents = 0;            ///< utilities mixed
  std::size_t state_size = 0;        ///< length of the global state (QMIX)
  std::size_t embed = 32;            ///< width of the mixing layer (QMIX)
  std::size_t hypernet_hidden = 64;  ///< hidden width of the W1 and w2 hypernetworks (QMIX)

  /// @brief Checks the shape.
  /// @throws std::invalid_argument if QMIX lacks a state or a width is zero.
  void validate() const {
    if (agents == 0) throw std::invalid_argument("mixer: no agents");
    if (mixing == Mixing::qmix && state_size == 0) {
      throw std::invalid_argument("mixer: QMIX needs a global state (the environment's state_size is 0)");
    }
    if (mixing == Mixing::qmix && (embed == 0 || hypernet_hidden == 0)) {
      throw std::invalid_argument("mixer: embed and hypernet_hidden must be positive");
    }
  }
};

/// @brief Where each QMIX hypernetwork sits in Mixer::nets.
namespace hypernet {
inline constexpr std::size_t w1 = 0;  ///< the first layer's weights
inline constexpr std::size_t b1 = 1;  ///< the first layer's bias
inline constexpr std::size_t w2 = 2;  ///< the second layer's weights
inline constexpr std::size_t v = 3;   ///< the state value (the second layer's bias)
}  // namespace hypernet

/// @brief A mixer: its shape and its hypernetworks (none for VDN).
/// @tparam Scalar float (training) or double (gradient checks).
template <class Scalar>
struct Mixer {
  MixerSpec spec;                     ///< the shape
  std::vector<nn::Mlp<Scalar>> nets;  ///< QMIX: W1, b1, w2, V (indexed as in namespace hypernet); VDN: none
};

/// @brief What a mixer's forward pass keeps for its backward pass.
/// @tparam Scalar float or double.
template <class Scalar>
struct MixerWorkspace {
  std::vector<nn::MlpWorkspace<Scalar>> nets;  ///< one per hypernetwork
  nn::Matrix<Scalar> hidden;                   ///< elu(|W1|^T q + b1), `embed x n`
  nn::Matrix<Scalar> agent_gradient;           ///< dL/dq after mix_backward, `agents x n`
};

/// @brief A freshly initialised mixer (orthogonal weights, as the agent networks).
/// @tparam Scalar float or double.
/// @param spec The shape (validated).
/// @param rng The generator for the weights (unused for VDN).
/// @return The mixer.
template <class Scalar>
[[nodiscard]] Mixer<Scalar> make_mixer(const MixerSpec& spec, Rng& rng) {
  spec.validate();
  Mixer<Scalar> m{spec, {}};
  if (spec.mixing == Mixing::vdn) return m;
  const auto net = [&](std::vector<std::size_t> hidden, std::size_t outputs) {
    nn::MlpSpec s;
    s.inputs = spec.state_size;
    s.hidden = std::move(hidden);
    s.outputs = outputs;
    s.activation = nn::Activation::relu;
    return nn::make_mlp<Scalar>(s, rng);
  };
  m.nets.push_back(net({spec.hypernet_hidden}, spec.agents * spec.embed));  // W1
  m.nets.push_back(net({}, spec.embed));                                     // b1
  m.nets.push_back(net({spec.hypernet_hidden}, spec.embed));                 // w2
  m.nets.push_back(net({spec.embed}, 1));                                    // V
  return m;
}

/// @brief Q_tot of n samples.
/// @tparam Scalar float or double.
/// @param mixer The mixer.
/// @param utilities `agents x n`: each agent's utility of its action.
/// @param states `state_size x n` (unused for VDN).
/// @param ws The workspace; keeps what mix_backward() needs.
/// @param out Receives n values.
template <class Scalar>
void mix(const Mixer<Scalar>& mixer, const std::type_identity_t<Eigen::Ref<const nn::Matrix<Scalar>>>& utilities,
         const std::type_identity_t<Eigen::Ref<const nn::Matrix<Scalar>>>& states, MixerWorkspace<Scalar>& ws, nn::Vector<Scalar>& out) {
  const Eigen::Index n = utilities.cols();
  const auto agents = static_cast<Eigen::Index>(mixer.spec.agents);
  if (utilities.rows() != agents) {
    throw std::invalid_argument("mix: " + std::to_string(utilities.rows()) + " utilities per sample, expected " +
                                std::to_string(agents));
  }
  out.resize(n);
  if (mixer.spec.mixing == Mixing::vdn) {
    out = utilities.colwise().sum().transpose();
    return;
  }
  ws.nets.resize(mixer.nets.size());
  for (std::size_t k = 0; k < mixer.nets.size(); ++k) {
    if (ws.nets[k].capacity < n) ws.nets[k].resize(mixer.nets[k].spec, static_cast<std::size_t>(n));
    nn::forward(mixer.nets[k], states, ws.nets[k]);
  }
  const auto embed = static_cast<Eigen::Index>(mixer.spec.embed);
  const auto weights1 = ws.nets[hypernet::w1].outputs.back().leftCols(n);
  const auto bias1 = ws.nets[hypernet::b1].outputs.back().leftCols(n);
  const auto weights2 = ws.nets[hypernet::w2].outputs.back().leftCols(n);
  const auto value = ws.nets[hypernet::v].outputs.back().leftCols(n);
  ws.hidden.resize(embed, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Map<const nn::Matrix<Scalar>> w(weights1.col(j).data(), agents, embed);
    for (Eigen::Index e = 0; e < embed; ++e) {
      const Scalar x = w.col(e).cwiseAbs().dot(utilities.col(j)) + bias1(e, j);
      ws.hidden(e, j) = x > Scalar(0) ? x : std::expm1(x);  // elu
    }
    out[j] = weights2.col(j).cwiseAbs().dot(ws.hidden.col(j)) + value(0, j);
  }
}

/// @brief Backpropagates dL/dQ_tot through the last mix(): the gradient with respect to
/// the utilities goes to `ws.agent_gradient`, the hypernetworks' to @p grads.
/// @tparam Scalar float or double.
/// @param mixer The mixer (unchanged since mix()).
/// @param utilities The utilities of that pass.
/// @param states The states of that pass.
/// @param total_gradient dL/dQ_tot, n values.
/// @param ws The workspace of that pass.
/// @param grads One gradient per hypernetwork (`grads[k] += dL/dtheta_k`); empty for VDN.
template <class Scalar>
void mix_backward(const Mixer<Scalar>& mixer, const std::type_identity_t<Eigen::Ref<const nn::Matrix<Scalar>>>& utilities,
                  const std::type_identity_t<Eigen::Ref<const nn::Matrix<Scalar>>>& states, const std::type_identity_t<nn::Vector<Scalar>>& total_gradient,
                  MixerWorkspace<Scalar>& ws, std::vector<nn::Vector<Scalar>>& grads) {
  const Eigen::Index n = utilities.cols();
  const auto agents = static_cast<Eigen::Index>(mixer.spec.agents);
  ws.agent_gradient.resize(agents, n);
  if (mixer.spec.mixing == Mixing::vdn) {
    ws.agent_gradient = total_gradient.transpose().replicate(agents, 1);
    return;
  }
  const auto embed = static_cast<Eigen::Index>(mixer.spec.embed);
  const auto weights1 = ws.nets[hypernet::w1].outputs.back().leftCols(n);
  const auto weights2 = ws.nets[hypernet::w2].outputs.back().leftCols(n);
  auto d_weights1 = nn::output_gradient(ws.nets[hypernet::w1]);
  auto d_bias1 = nn::output_gradient(ws.nets[hypernet::b1]);
  auto d_weights2 = nn::output_gradient(ws.nets[hypernet::w2]);
  auto d_value = nn::output_gradient(ws.nets[hypernet::v]);
  const auto sign = [](Scalar x) { return x > Scalar(0) ? Scalar(1) : x < Scalar(0) ? Scalar(-1) : Scalar(0); };
  for (Eigen::Index j = 0; j < n; ++j) {
    const Scalar g = total_gradient[j];
    d_value(0, j) = g;
    const Eigen::Map<const nn::Matrix<Scalar>> w(weights1.col(j).data(), agents, embed);
    Eigen::Map<nn::Matrix<Scalar>> dw(d_weights1.col(j).data(), agents, embed);
    ws.agent_gradient.col(j).setZero();
    for (Eigen::Index e = 0; e < embed; ++e) {
      const Scalar h = ws.hidden(e, j);
      d_weights2(e, j) = g * h * sign(weights2(e, j));
      // elu'(x) is 1 above zero and exp(x) = elu(x) + 1 below.
      const Scalar d_pre = g * std::abs(weights2(e, j)) * (h > Scalar(0) ? Scalar(1) : h + Scalar(1));
      d_bias1(e, j) = d_pre;
      for (Eigen::Index a = 0; a < agents; ++a) {
        dw(a, e) = d_pre * utilities(a, j) * sign(w(a, e));
        ws.agent_gradient(a, j) += d_pre * std::abs(w(a, e));
      }
    }
  }
  grads.resize(mixer.nets.size());
  for (std::size_t k = 0; k < mixer.nets.size(); ++k) {
    if (grads[k].size() != mixer.nets[k].parameters.size()) grads[k] = nn::Vector<Scalar>::Zero(mixer.nets[k].parameters.size());
    nn::backward(mixer.nets[k], states, ws.nets[k], grads[k]);
  }
}

/// @brief The name of a mixing ("vdn" or "qmix").
/// @param m The mixing.
/// @return Its name.
[[nodiscard]] constexpr std::string_view to_string(Mixing m) noexcept { return m == Mixing::vdn ? "vdn" : "qmix"; }

/// @brief A mixer's shape as JSON.
/// @param s The shape.
/// @return `{"mixing", "agents", "state_size", "embed", "hypernet_hidden"}`.
[[nodiscard]] inline nlohmann::json to_json(const MixerSpec& s) {
  return {{"mixing", std::string(to_string(s.mixing))},
          {"agents", s.agents},
          {"state_size", s.state_size},
          {"embed", s.embed},
          {"hypernet_hidden", s.hypernet_hidden}};
}

}  // namespace decpomdp::value
