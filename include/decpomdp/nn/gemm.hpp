/// @file gemm.hpp
/// @brief Matrix products for batches that never allocate: `C += op(A) op(B)` split into
/// blocks small enough that Eigen packs them on the stack.
///
/// Eigen's general matrix product takes its packing buffers from the stack when they fit
/// under `EIGEN_STACK_ALLOCATION_LIMIT` and from the heap otherwise. Splitting the depth
/// into slices of at most `gemm_depth_block` and the other two dimensions into blocks
/// of at most `gemm_side_block` keeps both buffers under the limit for any shape, at the
/// cost of re-reading C once per depth slice (C stays in cache: a block of it is at most
/// 256 x 256). The split depends on the shapes alone, so results are reproducible.
#pragma once

#include <algorithm>
#include <cstddef>

#include <Eigen/Core>

#include "decpomdp/nn/instances.hpp"

namespace decpomdp::nn {

/// @brief A dynamic column-major matrix (features x batch in this library).
/// @tparam Scalar float or double.
template <class Scalar>
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

/// @brief A dynamic column vector (flat parameters, gradients, moments).
/// @tparam Scalar float or double.
template <class Scalar>
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

/// @brief The first columns of a matrix (a batch's view of a workspace buffer).
/// @tparam Scalar float or double.
template <class Scalar>
using Columns = Eigen::Block<Matrix<Scalar>, Eigen::Dynamic, Eigen::Dynamic, true>;

/// @brief Longest side of a block of C in gemm_add (columns or rows).
inline constexpr Eigen::Index gemm_side_block = 256;

/// @brief Longest depth slice in gemm_add for a scalar type: the largest power of two with
/// `slice * gemm_side_block * sizeof(Scalar) <= EIGEN_STACK_ALLOCATION_LIMIT` (128 for float).
/// @tparam Scalar float or double.
template <class Scalar>
inline constexpr Eigen::Index gemm_depth_block = [] {
  Eigen::Index depth = 1;
  while (2 * depth * gemm_side_block * static_cast<Eigen::Index>(sizeof(Scalar)) <= EIGEN_STACK_ALLOCATION_LIMIT) {
    depth *= 2;
  }
  return depth;
}();

/// @brief `C += op(A) * op(B)` without heap allocation.
/// @tparam TransposeA Use the transpose of the stored @p a.
/// @tparam TransposeB Use the transpose of the stored @p b.
/// @tparam Scalar float or double.
/// @param c The m x n result, accumulated into.
/// @param a Stored m x k (k x m when transposed).
/// @param b Stored k x n (n x k when transposed).
template <bool TransposeA, bool TransposeB, class Scalar>
void gemm_add(Eigen::Ref<Matrix<Scalar>> c, const Eigen::Ref<const Matrix<Scalar>>& a,
              const Eigen::Ref<const Matrix<Scalar>>& b) {
  const Eigen::Index m = c.rows();
  const Eigen::Index n = c.cols();
  const Eigen::Index k = TransposeA ? a.rows() : a.cols();
  constexpr Eigen::Index depth_block = gemm_depth_block<Scalar>;
  for (Eigen::Index i = 0; i < m; i += gemm_side_block) {
    const Eigen::Index rows = std::min(gemm_side_block, m - i);
    for (Eigen::Index j = 0; j < n; j += gemm_side_block) {
      const Eigen::Index cols = std::min(gemm_side_block, n - j);
      auto out = c.block(i, j, rows, cols);
      for (Eigen::Index p = 0; p < k; p += depth_block) {
        const Eigen::Index depth = std::min(depth_block, k - p);
        if constexpr (!TransposeA && !TransposeB) {
          out.noalias() += a.block(i, p, rows, depth) * b.block(p, j, depth, cols);
        } else if constexpr (!TransposeA && TransposeB) {
          out.noalias() += a.block(i, p, rows, depth) * b.block(j, p, cols, depth).transpose();
        } else if constexpr (TransposeA && !TransposeB) {
          out.noalias() += a.block(p, i, depth, rows).transpose() * b.block(p, j, depth, cols);
        } else {
          out.noalias() += a.block(p, i, depth, rows).transpose() * b.block(j, p, cols, depth).transpose();
        }
      }
    }
  }
}

#ifdef DECPOMDP_NN_FLOAT_INSTANCE
DECPOMDP_NN_FLOAT_INSTANCE void gemm_add<false, false, float>(Eigen::Ref<Matrix<float>>, const Eigen::Ref<const Matrix<float>>&,
                                                              const Eigen::Ref<const Matrix<float>>&);
DECPOMDP_NN_FLOAT_INSTANCE void gemm_add<false, true, float>(Eigen::Ref<Matrix<float>>, const Eigen::Ref<const Matrix<float>>&,
                                                             const Eigen::Ref<const Matrix<float>>&);
DECPOMDP_NN_FLOAT_INSTANCE void gemm_add<true, false, float>(Eigen::Ref<Matrix<float>>, const Eigen::Ref<const Matrix<float>>&,
                                                             const Eigen::Ref<const Matrix<float>>&);
DECPOMDP_NN_FLOAT_INSTANCE void gemm_add<true, true, float>(Eigen::Ref<Matrix<float>>, const Eigen::Ref<const Matrix<float>>&,
                                                            const Eigen::Ref<const Matrix<float>>&);
#endif

}  // namespace decpomdp::nn
