/// @file mlp.hpp
/// @brief A multilayer perceptron on Eigen with an optional LayerNorm on its inputs, an
/// optional GRU before its output layer, orthogonal initialisation and a hand-written
/// backward pass.
///
/// Batches are column-major `features x batch` matrices, so a row-major buffer of
/// `batch` observation vectors (what VectorEnv writes) has exactly this memory layout.
/// All parameters live in one flat vector (LayerNorm gain and bias first, then per layer
/// the `outputs x inputs` column-major weights and the bias, then the GRU if any), so
/// optimisers, gradient clipping and serialisation work on one contiguous array; gradients
/// use the same layout.
///
/// A recurrent network (`recurrent > 0`) runs input -> LayerNorm -> hidden layers -> GRU ->
/// output layer over sequences (see gru.hpp for the column order and the start flags), so
/// its forward pass takes the state entering each sequence.
///
/// A convolutional encoder (`conv.filters > 0`, conv.hpp) sits between the LayerNorm and the
/// first hidden layer: it replaces the image planes at the input's start by its feature
/// maps, and the first layer reads those and the rest of the input. Its kernels follow the
/// LayerNorm in the flat vector.
///
/// A forward or backward pass allocates nothing: the activations live in an MlpWorkspace
/// sized once for the largest batch, bias and activation are applied in place on the
/// product's output, and products go through gemm_add.
///
/// @code
/// decpomdp::Rng rng{1};
/// decpomdp::nn::MlpSpec spec{.inputs = 8, .hidden = {64, 64}, .outputs = 3};
/// auto net = decpomdp::nn::make_mlp<float>(spec, rng);
/// decpomdp::nn::MlpWorkspace<float> ws(spec, 32);
/// decpomdp::nn::Matrix<float> x = decpomdp::nn::Matrix<float>::Random(8, 32);
/// auto y = decpomdp::nn::forward(net, x, ws);              // 3 x 32
/// decpomdp::nn::output_gradient(ws).setOnes();              // dL/dy
/// decpomdp::nn::Vector<float> grad = decpomdp::nn::Vector<float>::Zero(net.parameters.size());
/// decpomdp::nn::backward(net, x, ws, grad);                 // grad += dL/dtheta
/// @endcode
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "decpomdp/nn/activation.hpp"
#include "decpomdp/nn/conv.hpp"
#include "decpomdp/nn/gemm.hpp"
#include "decpomdp/nn/gru.hpp"
#include "decpomdp/nn/instances.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::nn {

/// @brief The shape of an MLP and how it is initialised.
struct MlpSpec {
  std::size_t inputs = 0;                  ///< input features
  std::vector<std::size_t> hidden;         ///< width of each hidden layer (may be empty)
  std::size_t outputs = 0;                 ///< output features
  Activation activation = Activation::tanh;  ///< nonlinearity after every hidden layer
  bool input_norm = false;                 ///< LayerNorm (with learned gain and bias) on the inputs
  double hidden_gain = 0.0;                ///< orthogonal-init gain of hidden layers; 0 = default_gain(activation)
  double output_gain = 1.0;                ///< orthogonal-init gain of the output layer (0.01 for a policy head)
  std::size_t recurrent = 0;               ///< width of a GRU between the hidden layers and the output layer (0 = none)
  ConvSpec conv{};                         ///< an encoder of the planes at the input's start (none by default)

  /// @brief Number of weight layers (hidden layers + the output layer; the GRU is apart).
  /// @return `hidden.size() + 1`.
  [[nodiscard]] std::size_t layer_count() const noexcept { return hidden.size() + 1; }
  /// @brief Width of what the first layer reads: the inputs, or with an encoder its feature
  /// maps and the inputs after the planes.
  /// @return The first layer's fan-in.
  [[nodiscard]] std::size_t encoded_inputs() const noexcept {
    return conv.enabled() ? conv.outputs() + inputs - conv.plane_inputs() : inputs;
  }
  /// @brief Input width of the GRU: the last hidden layer's width, or the encoded inputs.
  /// @return Its fan-in.
  [[nodiscard]] std::size_t gru_inputs() const noexcept { return hidden.empty() ? encoded_inputs() : hidden.back(); }
  /// @brief Input width of a layer.
  /// @param layer Layer index in [0, layer_count()).
  /// @return Its fan-in (the output layer reads the GRU where there is one).
  [[nodiscard]] std::size_t layer_inputs(std::size_t layer) const {
    if (recurrent > 0 && layer + 1 == layer_count()) return recurrent;
    return layer == 0 ? encoded_inputs() : hidden[layer - 1];
  }
  /// @brief Output width of a layer.
  /// @param layer Layer index in [0, layer_count()).
  /// @return Its fan-out.
  [[nodiscard]] std::size_t layer_outputs(std::size_t layer) const {
    return layer + 1 == layer_count() ? outputs : hidden[layer];
  }
  /// @brief Total number of parameters.
  /// @return The length of the flat parameter vector.
  [[nodiscard]] std::size_t parameter_count() const {
    std::size_t n = (input_norm ? 2 * inputs : 0) + conv.parameter_count();
    for (std::size_t l = 0; l < layer_count(); ++l) n += layer_outputs(l) * (layer_inputs(l) + 1);
    return n + (recurrent > 0 ? gru_parameter_count(gru_inputs(), recurrent) : 0);
  }
  /// @brief Checks the shape.
  /// @throws std::invalid_argument if a width is zero, a gain is negative or the encoder
  /// does not fit the inputs.
  void validate() const {
    if (inputs == 0 || outputs == 0) throw std::invalid_argument("MlpSpec: inputs and outputs must be positive");
    for (std::size_t h : hidden) {
      if (h == 0) throw std::invalid_argument("MlpSpec: hidden layer widths must be positive");
    }
    if (hidden_gain < 0.0 || output_gain < 0.0) throw std::invalid_argument("MlpSpec: gains must not be negative");
    conv.validate(inputs);
  }
  /// @brief Specs compare member by member.
  friend bool operator==(const MlpSpec&, const MlpSpec&) = default;
};

/// @brief An MlpSpec as JSON.
/// @param spec The spec.
/// @return `{"inputs", "hidden", "outputs", "activation", "input_norm", "hidden_gain", "output_gain"}`,
/// `"recurrent"` for a recurrent network and `"conv"` for one with an encoder (other specs are
/// written as before those existed).
[[nodiscard]] inline nlohmann::json spec_to_json(const MlpSpec& spec) {
  nlohmann::json j = {{"inputs", spec.inputs},           {"hidden", spec.hidden},
                      {"outputs", spec.outputs},         {"activation", std::string(to_string(spec.activation))},
                      {"input_norm", spec.input_norm},   {"hidden_gain", spec.hidden_gain},
                      {"output_gain", spec.output_gain}};
  if (spec.recurrent > 0) j["recurrent"] = spec.recurrent;
  if (spec.conv.enabled()) j["conv"] = conv_to_json(spec.conv);
  return j;
}

/// @brief Reads an MlpSpec written by spec_to_json().
/// @param j The JSON object.
/// @return The spec.
/// @throws std::invalid_argument when a field is missing or malformed.
[[nodiscard]] inline MlpSpec spec_from_json(const nlohmann::json& j) {
  try {
    MlpSpec spec;
    spec.inputs = j.at("inputs").get<std::size_t>();
    spec.hidden = j.at("hidden").get<std::vector<std::size_t>>();
    spec.outputs = j.at("outputs").get<std::size_t>();
    if (!from_string(j.at("activation").get<std::string>(), spec.activation)) {
      throw std::invalid_argument("unknown activation " + j.at("activation").dump());
    }
    spec.input_norm = j.at("input_norm").get<bool>();
    spec.hidden_gain = j.at("hidden_gain").get<double>();
    spec.output_gain = j.at("output_gain").get<double>();
    if (j.contains("recurrent")) spec.recurrent = j.at("recurrent").get<std::size_t>();
    if (j.contains("conv")) spec.conv = conv_from_json(j.at("conv"));
    spec.validate();
    return spec;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("network spec: ") + e.what());
  }
}

/// @brief Where each parameter block sits in the flat vector.
struct MlpLayout {
  std::size_t norm_gain = 0;              ///< offset of the LayerNorm gain (if any)
  std::size_t norm_bias = 0;              ///< offset of the LayerNorm bias (if any)
  std::size_t conv_weights = 0;           ///< offset of the encoder's kernels (`filters x patch`, if any)
  std::size_t conv_bias = 0;              ///< offset of the encoder's biases (if any)
  std::vector<std::size_t> weights;       ///< offset of each layer's weights
  std::vector<std::size_t> biases;        ///< offset of each layer's bias
  std::size_t gru = 0;                    ///< offset of the GRU (if any)
  std::size_t size = 0;                   ///< total length

  /// @brief Computes the layout of a spec.
  /// @param spec The network shape.
  explicit MlpLayout(const MlpSpec& spec) {
    std::size_t at = 0;
    if (spec.input_norm) {
      norm_gain = at;
      at += spec.inputs;
      norm_bias = at;
      at += spec.inputs;
    }
    if (spec.conv.enabled()) {
      conv_weights = at;
      at += spec.conv.filters * spec.conv.patch();
      conv_bias = at;
      at += spec.conv.filters;
    }
    for (std::size_t l = 0; l < spec.layer_count(); ++l) {
      weights.push_back(at);
      at += spec.layer_outputs(l) * spec.layer_inputs(l);
      biases.push_back(at);
      at += spec.layer_outputs(l);
    }
    gru = at;
    if (spec.recurrent > 0) at += gru_parameter_count(spec.gru_inputs(), spec.recurrent);
    size = at;
  }
};

/// @brief An MLP: its shape, the layout of its parameters and the parameters.
/// @tparam Scalar float (training) or double (gradient checks).
template <class Scalar>
struct Mlp {
  MlpSpec spec;            ///< the shape
  MlpLayout layout;        ///< where each block is in `parameters`
  Vector<Scalar> parameters;  ///< all parameters, flat

  /// @brief A network of the given shape with all parameters zero.
  /// @param s The shape (validated).
  explicit Mlp(MlpSpec s) : spec((s.validate(), std::move(s))), layout(spec) {
    parameters = Vector<Scalar>::Zero(static_cast<Eigen::Index>(layout.size));
  }

  /// @brief A layer's weights (`outputs x inputs`) inside any vector with this layout.
  /// @param flat Parameters, gradients or moments.
  /// @param layer Layer index.
  /// @return A writable view.
  [[nodiscard]] Eigen::Map<Matrix<Scalar>> weight(Vector<Scalar>& flat, std::size_t layer) const {
    return {flat.data() + layout.weights[layer], static_cast<Eigen::Index>(spec.layer_outputs(layer)),
            static_cast<Eigen::Index>(spec.layer_inputs(layer))};
  }
  /// @brief A layer's weights inside any vector with this layout.
  /// @param flat Parameters, gradients or moments.
  /// @param layer Layer index.
  /// @return A read-only view.
  [[nodiscard]] Eigen::Map<const Matrix<Scalar>> weight(const Vector<Scalar>& flat, std::size_t layer) const {
    return {flat.data() + layout.weights[layer], static_cast<Eigen::Index>(spec.layer_outputs(layer)),
            static_cast<Eigen::Index>(spec.layer_inputs(layer))};
  }
  /// @brief A layer's bias inside any vector with this layout.
  /// @param flat Parameters, gradients or moments.
  /// @param layer Layer index.
  /// @return A writable view.
  [[nodiscard]] Eigen::Map<Vector<Scalar>> bias(Vector<Scalar>& flat, std::size_t layer) const {
    return {flat.data() + layout.biases[layer], static_cast<Eigen::Index>(spec.layer_outputs(layer))};
  }
  /// @brief A layer's bias inside any vector with this layout.
  /// @param flat Parameters, gradients or moments.
  /// @param layer Layer index.
  /// @return A read-only view.
  [[nodiscard]] Eigen::Map<const Vector<Scalar>> bias(const Vector<Scalar>& flat, std::size_t layer) const {
    return {flat.data() + layout.biases[layer], static_cast<Eigen::Index>(spec.layer_outputs(layer))};
  }
  /// @brief The LayerNorm gain (requires `spec.input_norm`).
  /// @param flat Parameters, gradients or moments.
  /// @return A writable view.
  [[nodiscard]] Eigen::Map<Vector<Scalar>> norm_gain(Vector<Scalar>& flat) const {
    return {flat.data() + layout.norm_gain, static_cast<Eigen::Index>(spec.inputs)};
  }
  /// @brief The LayerNorm bias (requires `spec.input_norm`).
  /// @param flat Parameters, gradients or moments.
  /// @return A writable view.
  [[nodiscard]] Eigen::Map<Vector<Scalar>> norm_bias(Vector<Scalar>& flat) const {
    return {flat.data() + layout.norm_bias, static_cast<Eigen::Index>(spec.inputs)};
  }
  /// @brief The encoder's kernels, one row per filter (requires `spec.conv.enabled()`).
  /// @param flat Parameters, gradients or moments.
  /// @return A writable `filters x patch` view.
  [[nodiscard]] Eigen::Map<Matrix<Scalar>> conv_weight(Vector<Scalar>& flat) const {
    return {flat.data() + layout.conv_weights, static_cast<Eigen::Index>(spec.conv.filters),
            static_cast<Eigen::Index>(spec.conv.patch())};
  }
  /// @brief The encoder's kernels (requires `spec.conv.enabled()`).
  /// @param flat Parameters, gradients or moments.
  /// @return A read-only view.
  [[nodiscard]] Eigen::Map<const Matrix<Scalar>> conv_weight(const Vector<Scalar>& flat) const {
    return {flat.data() + layout.conv_weights, static_cast<Eigen::Index>(spec.conv.filters),
            static_cast<Eigen::Index>(spec.conv.patch())};
  }
  /// @brief The encoder's biases (requires `spec.conv.enabled()`).
  /// @param flat Parameters, gradients or moments.
  /// @return A writable view.
  [[nodiscard]] Eigen::Map<Vector<Scalar>> conv_bias(Vector<Scalar>& flat) const {
    return {flat.data() + layout.conv_bias, static_cast<Eigen::Index>(spec.conv.filters)};
  }
  /// @brief The encoder's biases (requires `spec.conv.enabled()`).
  /// @param flat Parameters, gradients or moments.
  /// @return A read-only view.
  [[nodiscard]] Eigen::Map<const Vector<Scalar>> conv_bias(const Vector<Scalar>& flat) const {
    return {flat.data() + layout.conv_bias, static_cast<Eigen::Index>(spec.conv.filters)};
  }
  /// @brief The GRU's blocks (requires `spec.recurrent > 0`).
  /// @param flat Parameters, gradients or moments.
  /// @return Writable views.
  [[nodiscard]] auto gru(Vector<Scalar>& flat) const {
    return gru_blocks(flat.data(), layout.gru, spec.gru_inputs(), spec.recurrent);
  }
  /// @brief The GRU's blocks (requires `spec.recurrent > 0`).
  /// @param flat Parameters, gradients or moments.
  /// @return Read-only views.
  [[nodiscard]] auto gru(const Vector<Scalar>& flat) const {
    return gru_blocks(flat.data(), layout.gru, spec.gru_inputs(), spec.recurrent);
  }
};

/// @brief Buffers of one forward and backward pass, sized once for the largest batch.
/// @tparam Scalar float or double.
template <class Scalar>
struct MlpWorkspace {
  Eigen::Index capacity = 0;            ///< most columns a pass may have
  Eigen::Index batch = 0;               ///< columns of the last forward pass
  std::vector<Matrix<Scalar>> outputs;  ///< per layer: post-activation outputs
  std::vector<Matrix<Scalar>> deltas;   ///< per layer: gradient with respect to the outputs
  Matrix<Scalar> norm_hat;              ///< LayerNorm: standardised inputs
  Matrix<Scalar> norm_out;              ///< LayerNorm: gain * standardised + bias
  Matrix<Scalar> norm_delta;            ///< gradient with respect to norm_out (or the inputs)
  Vector<Scalar> norm_rstd;             ///< LayerNorm: 1 / standard deviation per column
  Matrix<Scalar> patches;               ///< encoder: the gathered patches (`patch x positions * batch`)
  Matrix<Scalar> conv_out;              ///< encoder: activations, then their gradients (`filters x positions * batch`)
  Matrix<Scalar> patch_delta;           ///< encoder: gradient with respect to the patches
  Matrix<Scalar> encoded;               ///< encoder: what the first layer reads (feature maps, then the other inputs)
  Matrix<Scalar> encoded_delta;         ///< encoder: gradient with respect to `encoded`
  GruWorkspace<Scalar> gru;             ///< the GRU's pass (recurrent networks)

  MlpWorkspace() = default;
  /// @brief Allocates the buffers.
  /// @param spec The network shape.
  /// @param max_batch The most columns a pass will have.
  MlpWorkspace(const MlpSpec& spec, std::size_t max_batch) { resize(spec, max_batch); }

  /// @brief Re-allocates the buffers for another shape or batch size.
  /// @param spec The network shape.
  /// @param max_batch The most columns a pass will have.
  void resize(const MlpSpec& spec, std::size_t max_batch) {
    capacity = static_cast<Eigen::Index>(max_batch);
    outputs.resize(spec.layer_count());
    deltas.resize(spec.layer_count());
    for (std::size_t l = 0; l < spec.layer_count(); ++l) {
      outputs[l].resize(static_cast<Eigen::Index>(spec.layer_outputs(l)), capacity);
      deltas[l].resize(static_cast<Eigen::Index>(spec.layer_outputs(l)), capacity);
    }
    const auto in = static_cast<Eigen::Index>(spec.inputs);
    norm_delta.resize(in, capacity);
    if (spec.input_norm) {
      norm_hat.resize(in, capacity);
      norm_out.resize(in, capacity);
      norm_rstd.resize(capacity);
    }
    if (spec.recurrent > 0) gru.resize(spec.recurrent, max_batch);
    if (spec.conv.enabled()) {
      const auto columns = static_cast<Eigen::Index>(spec.conv.positions()) * capacity;
      patches.resize(static_cast<Eigen::Index>(spec.conv.patch()), columns);
      patch_delta.resize(patches.rows(), columns);
      conv_out.resize(static_cast<Eigen::Index>(spec.conv.filters), columns);
      encoded.resize(static_cast<Eigen::Index>(spec.encoded_inputs()), capacity);
      encoded_delta.resize(encoded.rows(), capacity);
    }
  }
};

/// @brief LayerNorm epsilon added to the variance.
inline constexpr double layer_norm_epsilon = 1e-5;

namespace detail {

// Sums run in 16 lanes, lane k over the elements k, k + 16, ... from the column's start;
// then the lanes are added pairwise and the tail in order. That vectorises (two independent
// AVX accumulators for floats), and a column still gives the same bits wherever it sits in a
// batch, whatever its alignment.
inline constexpr Eigen::Index lane_count = 16;
template <class Scalar>
using Lanes = Eigen::Array<Scalar, lane_count, 1>;

template <class Scalar>
Scalar add_lanes(Lanes<Scalar> acc) {
  for (Eigen::Index half = lane_count / 2; half > 0; half /= 2) acc.head(half) += acc.segment(half, half);
  return acc[0];
}

template <class Scalar>
Scalar lane_sum(const Scalar* a, Eigen::Index d) {
  using L = Lanes<Scalar>;
  L acc = L::Zero();
  Eigen::Index i = 0;
  for (; i + lane_count <= d; i += lane_count) acc += Eigen::Map<const L>(a + i);
  Scalar sum = add_lanes(acc);
  for (; i < d; ++i) sum += a[i];
  return sum;
}

template <class Scalar>
Scalar lane_dot(const Scalar* a, const Scalar* b, Eigen::Index d) {
  using L = Lanes<Scalar>;
  L acc = L::Zero();
  Eigen::Index i = 0;
  for (; i + lane_count <= d; i += lane_count) acc += Eigen::Map<const L>(a + i) * Eigen::Map<const L>(b + i);
  Scalar sum = add_lanes(acc);
  for (; i < d; ++i) sum += a[i] * b[i];
  return sum;
}

template <class Scalar>
using ColumnArray = Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>>;
template <class Scalar>
using ConstColumnArray = Eigen::Map<const Eigen::Array<Scalar, Eigen::Dynamic, 1>>;

template <class Scalar>
void layer_norm_forward(const Eigen::Ref<const Matrix<Scalar>>& x, const Scalar* gain_data, const Scalar* bias_data,
                        MlpWorkspace<Scalar>& ws) {
  const Eigen::Index d = x.rows();
  const ConstColumnArray<Scalar> gain(gain_data, d), bias(bias_data, d);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    const ConstColumnArray<Scalar> in(x.col(j).data(), d);
    ColumnArray<Scalar> hat(ws.norm_hat.col(j).data(), d);
    const Scalar mean = lane_sum(in.data(), d) / static_cast<Scalar>(d);
    hat = in - mean;  // centred first: the variance of the centred values loses no precision
    const Scalar var = lane_dot(hat.data(), hat.data(), d) / static_cast<Scalar>(d);
    const Scalar rstd = Scalar(1) / std::sqrt(var + static_cast<Scalar>(layer_norm_epsilon));
    ws.norm_rstd[j] = rstd;
    hat *= rstd;
    ColumnArray<Scalar>(ws.norm_out.col(j).data(), d) = gain * hat + bias;
  }
}

// Overwrites ws.norm_delta with dL/d(hat) on the way.
template <class Scalar>
void layer_norm_backward(const Mlp<Scalar>& net, MlpWorkspace<Scalar>& ws, Vector<Scalar>& grad,
                         Matrix<Scalar>* input_gradient) {
  const Eigen::Index d = static_cast<Eigen::Index>(net.spec.inputs);
  const ConstColumnArray<Scalar> gain(net.parameters.data() + net.layout.norm_gain, d);
  ColumnArray<Scalar> dgain(grad.data() + net.layout.norm_gain, d), dbias(grad.data() + net.layout.norm_bias, d);
  for (Eigen::Index j = 0; j < ws.batch; ++j) {
    ColumnArray<Scalar> dy(ws.norm_delta.col(j).data(), d);
    const ConstColumnArray<Scalar> hat(ws.norm_hat.col(j).data(), d);
    dgain += dy * hat;
    dbias += dy;
    if (input_gradient == nullptr) continue;
    dy *= gain;  // now dL/d(hat)
    const Scalar mean_dhat = lane_sum(dy.data(), d) / static_cast<Scalar>(d);
    const Scalar mean_dhat_hat = lane_dot(dy.data(), hat.data(), d) / static_cast<Scalar>(d);
    ColumnArray<Scalar>(input_gradient->col(j).data(), d) = ws.norm_rstd[j] * (dy - mean_dhat - hat * mean_dhat_hat);
  }
}

// What the encoder (or the first layer without one) reads: the input, or the normalised input
// with input LayerNorm.
template <class Scalar>
Eigen::Ref<const Matrix<Scalar>> network_input(const Mlp<Scalar>& net, const Eigen::Ref<const Matrix<Scalar>>& input,
                                               const MlpWorkspace<Scalar>& ws) {
  if (net.spec.input_norm) return ws.norm_out.leftCols(ws.batch);
  return input;
}

// The input of hidden layer l in the last forward pass (for l = 0 the encoder's output, or
// the network's input).
template <class Scalar>
Eigen::Ref<const Matrix<Scalar>> layer_input(const Mlp<Scalar>& net, const Eigen::Ref<const Matrix<Scalar>>& input,
                                             const MlpWorkspace<Scalar>& ws, std::size_t l) {
  if (l > 0) return ws.outputs[l - 1].leftCols(ws.batch);
  if (net.spec.conv.enabled()) return ws.encoded.leftCols(ws.batch);
  return network_input(net, input, ws);
}

// The encoder's pass: kernels times the batch's patches, the activation, then per column the
// feature maps followed by the inputs after the planes.
template <class Scalar>
void conv_forward(const Mlp<Scalar>& net, const Eigen::Ref<const Matrix<Scalar>>& x, MlpWorkspace<Scalar>& ws) {
  const ConvSpec& c = net.spec.conv;
  const Eigen::Index n = x.cols();
  const auto columns = static_cast<Eigen::Index>(c.positions()) * n;
  const auto maps = static_cast<Eigen::Index>(c.outputs());
  const auto planes = static_cast<Eigen::Index>(c.plane_inputs());
  const Eigen::Index rest = x.rows() - planes;
  gather_patches<Scalar>(c, x, ws.patches.leftCols(columns));
  auto y = ws.conv_out.leftCols(columns);
  y.colwise() = net.conv_bias(net.parameters);
  gemm_add<false, false, Scalar>(y, net.conv_weight(net.parameters), ws.patches.leftCols(columns));
  activate(net.spec.activation, y);
  for (Eigen::Index j = 0; j < n; ++j) {
    ws.encoded.col(j).head(maps) = Eigen::Map<const Vector<Scalar>>(y.data() + j * maps, maps);
    ws.encoded.col(j).tail(rest) = x.col(j).tail(rest);
  }
}

// The encoder's backward pass from ws.encoded_delta: the kernels' gradients, and dL/dx into
// @p x_gradient when it is not null.
template <class Scalar>
void conv_backward(const Mlp<Scalar>& net, MlpWorkspace<Scalar>& ws, Vector<Scalar>& grad, Matrix<Scalar>* x_gradient) {
  const ConvSpec& c = net.spec.conv;
  const Eigen::Index n = ws.batch;
  const auto columns = static_cast<Eigen::Index>(c.positions()) * n;
  const auto maps = static_cast<Eigen::Index>(c.outputs());
  const auto planes = static_cast<Eigen::Index>(c.plane_inputs());
  const Eigen::Index rest = static_cast<Eigen::Index>(net.spec.inputs) - planes;
  // dL/d(pre-activation) overwrites the activations once activation_backward has read them.
  auto y = ws.conv_out.leftCols(columns);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::Map<Vector<Scalar>> out(y.data() + j * maps, maps);
    auto delta = ws.encoded_delta.col(j).head(maps);
    activation_backward(net.spec.activation, delta, out);
    out = delta;
  }
  gemm_add<false, true, Scalar>(net.conv_weight(grad), y, ws.patches.leftCols(columns));
  net.conv_bias(grad) += y.rowwise().sum();
  if (x_gradient == nullptr) return;
  auto dpatches = ws.patch_delta.leftCols(columns);
  dpatches.setZero();
  gemm_add<true, false, Scalar>(dpatches, net.conv_weight(net.parameters), y);
  auto dx = x_gradient->leftCols(n);
  dx.topRows(planes).setZero();
  scatter_patches<Scalar>(c, dpatches, dx);
  dx.bottomRows(rest) = ws.encoded_delta.leftCols(n).bottomRows(rest);
}

template <class Scalar>
Columns<Scalar> forward(const Mlp<Scalar>& net, const Eigen::Ref<const Matrix<Scalar>>& input, MlpWorkspace<Scalar>& ws,
                        const Eigen::Ref<const Matrix<Scalar>>* initial, std::span<const std::uint8_t> starts) {
  const Eigen::Index n = input.cols();
  if (input.rows() != static_cast<Eigen::Index>(net.spec.inputs) || n > ws.capacity ||
      ws.outputs.size() != net.spec.layer_count()) {
    throw std::invalid_argument("nn::forward: input is " + std::to_string(input.rows()) + " x " + std::to_string(n) +
                                ", the network takes " + std::to_string(net.spec.inputs) +
                                " rows and the workspace at most " + std::to_string(ws.capacity) + " columns");
  }
  const bool recurrent = net.spec.recurrent > 0;
  if (recurrent != (initial != nullptr)) {
    throw std::invalid_argument(recurrent ? "nn::forward: a recurrent network needs the state entering its sequences"
                                          : "nn::forward: a feed-forward network takes no sequence state");
  }
  if (recurrent) {
    const Eigen::Index b = initial->cols();
    if (initial->rows() != static_cast<Eigen::Index>(net.spec.recurrent) || b == 0 || n % b != 0 ||
        starts.size() != static_cast<std::size_t>(n) || ws.gru.capacity < n) {
      throw std::invalid_argument("nn::forward: " + std::to_string(n) + " columns with " +
                                  std::to_string(starts.size()) + " start flags and an entering state of " +
                                  std::to_string(initial->rows()) + " x " + std::to_string(b) + "; expected " +
                                  std::to_string(net.spec.recurrent) + " rows, whole sequences and a flag per column");
    }
  }
  ws.batch = n;
  const std::size_t last = net.spec.layer_count() - 1;
  auto layer = [&](std::size_t l, const Eigen::Ref<const Matrix<Scalar>>& in) {
    auto out = ws.outputs[l].leftCols(n);
    out.colwise() = net.bias(net.parameters, l);
    gemm_add<false, false, Scalar>(out, net.weight(net.parameters, l), in);
    activate(l == last ? Activation::identity : net.spec.activation, out);
  };
  if (net.spec.input_norm) {
    layer_norm_forward<Scalar>(input, net.parameters.data() + net.layout.norm_gain,
                               net.parameters.data() + net.layout.norm_bias, ws);
  }
  if (net.spec.conv.enabled()) conv_forward(net, network_input(net, input, ws), ws);
  const auto features = [&](std::size_t l) { return layer_input(net, input, ws, l); };
  for (std::size_t l = 0; l < last; ++l) layer(l, features(l));
  if (recurrent) {
    gru_forward<Scalar>(net.gru(net.parameters), features(last), *initial, starts, ws.gru);
    layer(last, ws.gru.outputs.leftCols(n));
  } else {
    layer(last, features(last));
  }
  return ws.outputs[last].leftCols(n);
}

}  // namespace detail

/// @brief Runs a feed-forward network on a batch.
/// @tparam Scalar float or double.
/// @param net The network.
/// @param input `inputs x n` (n at most the workspace's capacity).
/// @param ws The workspace; keeps what backward() needs.
/// @return A view of the `outputs x n` result inside @p ws (valid until the next pass).
/// @throws std::invalid_argument if the input's shape does not fit or the network is recurrent.
template <class Scalar>
Columns<Scalar> forward(const Mlp<Scalar>& net, const std::type_identity_t<Eigen::Ref<const Matrix<Scalar>>>& input,
                        MlpWorkspace<Scalar>& ws) {
  return detail::forward<Scalar>(net, input, ws, nullptr, {});
}

/// @brief Runs a recurrent network over B sequences of equal length (time-major columns,
/// see gru.hpp); the GRU's outputs, the state after each column, stay in `ws.gru.outputs`.
/// @tparam Scalar float or double.
/// @param net The network (`spec.recurrent > 0`).
/// @param input `inputs x n`, n a multiple of B.
/// @param ws The workspace; keeps what backward() needs.
/// @param initial `recurrent x B`: the state entering each sequence.
/// @param starts n flags: non-zero where an episode starts (the state entering it is zero).
/// @return A view of the `outputs x n` result inside @p ws (valid until the next pass).
/// @throws std::invalid_argument if a shape does not fit or the network is not recurrent.
template <class Scalar>
Columns<Scalar> forward(const Mlp<Scalar>& net, const std::type_identity_t<Eigen::Ref<const Matrix<Scalar>>>& input,
                        MlpWorkspace<Scalar>& ws,
                        const std::type_identity_t<Eigen::Ref<const Matrix<Scalar>>>& initial,
                        std::span<const std::uint8_t> starts) {
  return detail::forward<Scalar>(net, input, ws, &initial, starts);
}

/// @brief Where the caller writes dL/d(output) of the last forward pass before backward().
/// @tparam Scalar float or double.
/// @param ws The workspace of that pass.
/// @return A writable `outputs x n` view.
template <class Scalar>
Columns<Scalar> output_gradient(MlpWorkspace<Scalar>& ws) {
  return ws.deltas.back().leftCols(ws.batch);
}

/// @brief Backpropagates the gradient in output_gradient(ws) through the last forward pass
/// (for a recurrent network, through time back to each sequence's entering state, which is
/// taken as given).
/// @tparam Scalar float or double.
/// @param net The network (unchanged since the forward pass).
/// @param input The input of that pass.
/// @param ws Its workspace (the deltas are overwritten).
/// @param grad Receives `grad += dL/dtheta` (same layout as `net.parameters`).
/// @param input_gradient If not null, receives dL/d(input) (`inputs x n`, resized as needed).
template <class Scalar>
void backward(const Mlp<Scalar>& net, const std::type_identity_t<Eigen::Ref<const Matrix<Scalar>>>& input,
              MlpWorkspace<Scalar>& ws,
              Vector<Scalar>& grad, Matrix<Scalar>* input_gradient = nullptr) {
  const Eigen::Index n = ws.batch;
  const std::size_t last = net.spec.layer_count() - 1;
  const bool recurrent = net.spec.recurrent > 0;
  if (input_gradient != nullptr) input_gradient->resize(static_cast<Eigen::Index>(net.spec.inputs), n);
  // The gradient below the first layer goes to the encoder's output, or to the norm's output
  // with LayerNorm, else straight to the input.
  Matrix<Scalar>* const input_target = net.spec.input_norm ? &ws.norm_delta : input_gradient;
  Matrix<Scalar>* const first_target = net.spec.conv.enabled() ? &ws.encoded_delta : input_target;
  const auto features = [&](std::size_t l) { return detail::layer_input(net, input, ws, l); };
  for (std::size_t l = last + 1; l-- > 0;) {
    auto delta = ws.deltas[l].leftCols(n);
    if (l != last) activation_backward(net.spec.activation, delta, ws.outputs[l].leftCols(n));
    const bool reads_gru = recurrent && l == last;
    if (reads_gru) {
      gemm_add<false, true, Scalar>(net.weight(grad, l), delta, ws.gru.outputs.leftCols(n));
    } else {
      gemm_add<false, true, Scalar>(net.weight(grad, l), delta, features(l));
    }
    net.bias(grad, l) += delta.rowwise().sum();
    Matrix<Scalar>* const below = reads_gru ? &ws.gru.output_gradient : l > 0 ? &ws.deltas[l - 1] : first_target;
    if (below != nullptr) {
      auto to = below->leftCols(n);
      to.setZero();
      gemm_add<true, false, Scalar>(to, net.weight(net.parameters, l), delta);
    }
    if (reads_gru) {
      auto blocks = net.gru(grad);
      gru_backward<Scalar>(net.gru(net.parameters), features(last), ws.gru, blocks,
                           last > 0 ? &ws.deltas[last - 1] : first_target, nullptr);
    }
  }
  if (net.spec.conv.enabled()) detail::conv_backward(net, ws, grad, input_target);
  if (net.spec.input_norm) detail::layer_norm_backward(net, ws, grad, input_gradient);
}

/// @brief Fills a matrix with a scaled orthogonal matrix (Saxe et al.): a Gaussian matrix's
/// QR factor with the signs of R's diagonal, times @p gain. Rows (or columns, whichever
/// are fewer) are orthonormal before scaling.
/// @tparam Derived A writable Eigen matrix expression (a matrix, a block or a map).
/// @param target The matrix to fill (taken by const reference, Eigen's idiom for writable
/// temporaries such as maps).
/// @param gain The scale.
/// @param rng The generator (drawn `rows * cols` times).
template <class Derived>
void orthogonal_init(const Eigen::MatrixBase<Derived>& target, double gain, Rng& rng) {
  auto& w = const_cast<Eigen::MatrixBase<Derived>&>(target);
  const Eigen::Index rows = w.rows();
  const Eigen::Index cols = w.cols();
  const Eigen::Index tall = std::max(rows, cols);
  const Eigen::Index wide = std::min(rows, cols);
  Eigen::MatrixXd g(tall, wide);
  for (Eigen::Index j = 0; j < wide; ++j) {
    for (Eigen::Index i = 0; i < tall; ++i) g(i, j) = rng.normal();
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(tall, wide);
  const Eigen::MatrixXd r = qr.matrixQR();
  for (Eigen::Index j = 0; j < wide; ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  q *= gain;
  if (rows >= cols) {
    w = q.cast<typename Derived::Scalar>();
  } else {
    w = q.transpose().cast<typename Derived::Scalar>();
  }
}

/// @brief A network with orthogonal weights (hidden gain for hidden layers and the encoder's
/// kernels, output gain for the last layer), zero biases and a unit LayerNorm.
/// @tparam Scalar float or double.
/// @param spec The shape.
/// @param rng The generator for the weights.
/// @return The initialised network.
template <class Scalar>
[[nodiscard]] Mlp<Scalar> make_mlp(const MlpSpec& spec, Rng& rng) {
  Mlp<Scalar> net(spec);
  if (spec.input_norm) net.norm_gain(net.parameters).setOnes();
  const double hidden_gain = spec.hidden_gain > 0.0 ? spec.hidden_gain : default_gain(spec.activation);
  for (std::size_t l = 0; l < spec.layer_count(); ++l) {
    const double gain = l + 1 == spec.layer_count() ? spec.output_gain : hidden_gain;
    orthogonal_init(net.weight(net.parameters, l), gain, rng);
  }
  if (spec.conv.enabled()) orthogonal_init(net.conv_weight(net.parameters), hidden_gain, rng);
  if (spec.recurrent > 0) {  // unit gain, as for the GRUs of recurrent MAPPO
    auto gru = net.gru(net.parameters);
    orthogonal_init(gru.w, 1.0, rng);
    orthogonal_init(gru.u, 1.0, rng);
  }
  return net;
}

#ifdef DECPOMDP_NN_FLOAT_INSTANCE
DECPOMDP_NN_FLOAT_INSTANCE Mlp<float> make_mlp<float>(const MlpSpec&, Rng&);
DECPOMDP_NN_FLOAT_INSTANCE Columns<float> forward<float>(const Mlp<float>&, const Eigen::Ref<const Matrix<float>>&,
                                                         MlpWorkspace<float>&);
DECPOMDP_NN_FLOAT_INSTANCE Columns<float> forward<float>(const Mlp<float>&, const Eigen::Ref<const Matrix<float>>&,
                                                         MlpWorkspace<float>&, const Eigen::Ref<const Matrix<float>>&,
                                                         std::span<const std::uint8_t>);
DECPOMDP_NN_FLOAT_INSTANCE void backward<float>(const Mlp<float>&, const Eigen::Ref<const Matrix<float>>&,
                                                MlpWorkspace<float>&, Vector<float>&, Matrix<float>*);
#endif

}  // namespace decpomdp::nn
