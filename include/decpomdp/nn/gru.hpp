/// @file gru.hpp
/// @brief A gated recurrent unit (Cho et al. 2014, in the form PyTorch uses) over a batch of
/// sequences, with backpropagation through time.
///
/// With x the input and h the state entering a step:
///   r = sigmoid(W_r x + b_r + U_r h + c_r),  z = sigmoid(W_z x + b_z + U_z h + c_z),
///   n = tanh(W_n x + b_n + r * (U_n h + c_n)),  h' = (1 - z) * n + z * h.
/// W is `3H x I` (rows r, z, n), U is `3H x H`, b and c have 3H entries.
///
/// Columns are time-major: column `t * B + s` is sequence s at step t, for B sequences of
/// equal length side by side. A start flag per column marks the first step of an episode:
/// the state entering it is zero, whatever came before, and no gradient flows back past it.
/// The state entering each sequence's first column is given; backpropagation stops there
/// (truncated backpropagation through time).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "decpomdp/nn/gemm.hpp"

namespace decpomdp::nn {

/// @brief A GRU's parameters (or gradients, or moments) as views into a flat vector.
/// @tparam MatrixMap `Eigen::Map<Matrix<S>>` or `Eigen::Map<const Matrix<S>>`.
/// @tparam VectorMap The matching vector map.
template <class MatrixMap, class VectorMap>
struct GruBlocks {
  MatrixMap w;   ///< input weights, `3H x I`
  MatrixMap u;   ///< state weights, `3H x H`
  VectorMap bw;  ///< input bias, 3H
  VectorMap bu;  ///< state bias, 3H
};

/// @brief Number of parameters of a GRU.
/// @param inputs I.
/// @param hidden H.
/// @return `3H (I + H + 2)`.
[[nodiscard]] constexpr std::size_t gru_parameter_count(std::size_t inputs, std::size_t hidden) noexcept {
  return 3 * hidden * (inputs + hidden + 2);
}

/// @brief The GRU blocks of a flat vector, starting at @p offset (w, u, bw, bu in this order).
/// @tparam Element float or double, const for read-only views.
/// @param data The flat vector's data.
/// @param offset Where the GRU starts.
/// @param inputs I.
/// @param hidden H.
/// @return Views, writable unless @p Element is const.
template <class Element>
[[nodiscard]] auto gru_blocks(Element* data, std::size_t offset, std::size_t inputs, std::size_t hidden) {
  using Scalar = std::remove_const_t<Element>;
  using MatrixView = Eigen::Map<std::conditional_t<std::is_const_v<Element>, const Matrix<Scalar>, Matrix<Scalar>>>;
  using VectorView = Eigen::Map<std::conditional_t<std::is_const_v<Element>, const Vector<Scalar>, Vector<Scalar>>>;
  const auto g = static_cast<Eigen::Index>(3 * hidden), i = static_cast<Eigen::Index>(inputs),
             h = static_cast<Eigen::Index>(hidden);
  Element* at = data + offset;
  return GruBlocks<MatrixView, VectorView>{{at, g, i}, {at + g * i, g, h}, {at + g * (i + h), g}, {at + g * (i + h) + g, g}};
}

/// @brief What a GRU pass keeps for its backward pass, sized once for the most columns.
/// @tparam Scalar float or double.
template <class Scalar>
struct GruWorkspace {
  Eigen::Index capacity = 0;          ///< most columns a pass may have
  Eigen::Index columns = 0;           ///< columns of the last pass
  Eigen::Index sequences = 0;         ///< B of the last pass
  Matrix<Scalar> gates;               ///< r, z, n per column (`3H x N`); first W x + b
  Matrix<Scalar> state_n;             ///< U_n h + c_n per column
  Matrix<Scalar> entering;            ///< the state entering each column (zero at a start)
  Matrix<Scalar> outputs;             ///< h' per column
  Matrix<Scalar> output_gradient;     ///< dL/dh' per column, written by the caller
  Matrix<Scalar> pre_gradient;        ///< dL/d(W x + b) per column
  Matrix<Scalar> step;                ///< one step's `3H x B` state product, then its gradient
  Matrix<Scalar> carry;               ///< dL/dh flowing to the step before
  Matrix<Scalar> delta;               ///< one step's dL/dh'
  std::vector<std::uint8_t> starts;   ///< the start flags of the last pass

  GruWorkspace() = default;
  /// @brief Allocates the buffers.
  /// @param hidden H.
  /// @param max_columns The most columns a pass will have.
  void resize(std::size_t hidden, std::size_t max_columns) {
    capacity = static_cast<Eigen::Index>(max_columns);
    const auto h = static_cast<Eigen::Index>(hidden);
    for (Matrix<Scalar>* m : {&gates, &pre_gradient, &step}) m->resize(3 * h, capacity);
    for (Matrix<Scalar>* m : {&state_n, &entering, &outputs, &output_gradient, &carry, &delta}) m->resize(h, capacity);
    starts.assign(max_columns, 0);
  }
};

/// @brief Runs the GRU over B sequences.
/// @tparam Scalar float or double.
/// @tparam Blocks GruBlocks of the parameters.
/// @param p The parameters.
/// @param input `I x N`, time-major (N = steps x B).
/// @param initial `H x B`: the state entering each sequence's first step.
/// @param starts N flags (non-zero: an episode starts at that column).
/// @param ws The workspace (N at most its capacity); the outputs are `ws.outputs.leftCols(N)`.
template <class Scalar, class Blocks>
void gru_forward(const Blocks& p, const Eigen::Ref<const Matrix<Scalar>>& input,
                 const Eigen::Ref<const Matrix<Scalar>>& initial, std::span<const std::uint8_t> starts,
                 GruWorkspace<Scalar>& ws) {
  const Eigen::Index n = input.cols(), b = initial.cols(), h = p.u.cols();
  ws.columns = n;
  ws.sequences = b;
  std::copy(starts.begin(), starts.end(), ws.starts.begin());
  auto gates = ws.gates.leftCols(n);
  gates.colwise() = p.bw;
  gemm_add<false, false, Scalar>(gates, p.w, input);
  for (Eigen::Index first = 0; first < n; first += b) {
    auto entering = ws.entering.middleCols(first, b);
    for (Eigen::Index s = 0; s < b; ++s) {
      if (starts[static_cast<std::size_t>(first + s)] != 0) {
        entering.col(s).setZero();
      } else if (first == 0) {
        entering.col(s) = initial.col(s);
      } else {
        entering.col(s) = ws.outputs.col(first - b + s);
      }
    }
    auto step = ws.step.leftCols(b);
    step.colwise() = p.bu;
    gemm_add<false, false, Scalar>(step, p.u, entering);
    auto g = gates.middleCols(first, b);
    auto r = g.topRows(h).array(), z = g.middleRows(h, h).array(), cand = g.bottomRows(h).array();
    r = (Scalar(1) + (-(r + step.topRows(h).array())).exp()).inverse();
    z = (Scalar(1) + (-(z + step.middleRows(h, h).array())).exp()).inverse();
    ws.state_n.middleCols(first, b) = step.bottomRows(h);
    cand = (cand + r * step.bottomRows(h).array()).tanh();
    ws.outputs.middleCols(first, b).array() = (Scalar(1) - z) * cand + z * entering.array();
  }
}

/// @brief Backpropagates `ws.output_gradient` through the last gru_forward().
/// @tparam Scalar float or double.
/// @tparam Blocks GruBlocks of the parameters.
/// @tparam GradBlocks Writable GruBlocks of the gradient.
/// @param p The parameters (unchanged since the forward pass).
/// @param input The input of that pass.
/// @param ws Its workspace.
/// @param grad Receives `grad += dL/dtheta`.
/// @param input_gradient If not null, its first N columns receive dL/d(input) (overwritten).
/// @param initial_gradient If not null, its first B columns receive dL/d(initial) (overwritten).
template <class Scalar, class Blocks, class GradBlocks>
void gru_backward(const Blocks& p, const Eigen::Ref<const Matrix<Scalar>>& input, GruWorkspace<Scalar>& ws,
                  GradBlocks& grad, Matrix<Scalar>* input_gradient, Matrix<Scalar>* initial_gradient) {
  const Eigen::Index n = ws.columns, b = ws.sequences, h = p.u.cols();
  auto carry = ws.carry.leftCols(b);
  carry.setZero();
  for (Eigen::Index first = n - b; first >= 0; first -= b) {
    const auto g = ws.gates.middleCols(first, b);
    const auto r = g.topRows(h).array(), z = g.middleRows(h, h).array(), cand = g.bottomRows(h).array();
    const auto entering = ws.entering.middleCols(first, b);
    auto pre = ws.pre_gradient.middleCols(first, b);
    auto dh_matrix = ws.delta.leftCols(b);
    dh_matrix = ws.output_gradient.middleCols(first, b) + carry;
    const auto dh = dh_matrix.array();
    auto d_cand = pre.bottomRows(h).array();
    d_cand = dh * (Scalar(1) - z) * (Scalar(1) - cand.square());
    pre.middleRows(h, h).array() = dh * (entering.array() - cand) * z * (Scalar(1) - z);
    pre.topRows(h).array() = d_cand * ws.state_n.middleCols(first, b).array() * r * (Scalar(1) - r);
    auto d_step = ws.step.leftCols(b);
    d_step.topRows(2 * h) = pre.topRows(2 * h);
    d_step.bottomRows(h).array() = d_cand * r;
    gemm_add<false, true, Scalar>(grad.u, d_step, entering);
    grad.bu += d_step.rowwise().sum();
    carry.array() = dh * z;
    gemm_add<true, false, Scalar>(carry, p.u, d_step);
    for (Eigen::Index s = 0; s < b; ++s) {
      if (ws.starts[static_cast<std::size_t>(first + s)] != 0) carry.col(s).setZero();
    }
  }
  if (initial_gradient != nullptr) initial_gradient->leftCols(b) = carry;
  const auto pre = ws.pre_gradient.leftCols(n);
  gemm_add<false, true, Scalar>(grad.w, pre, input);
  grad.bw += pre.rowwise().sum();
  if (input_gradient != nullptr) {
    auto below = input_gradient->leftCols(n);
    below.setZero();
    gemm_add<true, false, Scalar>(below, p.w, pre);
  }
}

}  // namespace decpomdp::nn
