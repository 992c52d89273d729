/// @file conv.hpp
/// @brief A convolutional encoder of image planes at the start of a network's input: the
/// shape, and the patch gathering (im2col) and scattering (its adjoint) of its passes.
///
/// The planes are the input's first `channels x height x width` features, channel-major,
/// each plane row-major (how the Smorphi window is written). The encoder is one convolution
/// with stride 1 and no padding: `filters` kernels of `channels x kernel x kernel` weights
/// and a bias each, followed by the network's activation. Its output replaces the planes:
/// per sample the `filters` values of each output position, positions row-major, then the
/// input's features after the planes, as they were. One product of the kernels with the
/// gathered patches of the whole batch computes it, so it costs one gemm like a layer.
#pragma once

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "decpomdp/nn/gemm.hpp"

namespace decpomdp::nn {

/// @brief The shape of a convolutional encoder (none while `filters` is 0).
struct ConvSpec {
  std::size_t channels = 0;  ///< planes at the input's start
  std::size_t height = 0;    ///< rows of each plane
  std::size_t width = 0;     ///< columns of each plane
  std::size_t filters = 0;   ///< kernels (output features per position); 0: no encoder
  std::size_t kernel = 3;    ///< side of each kernel

  /// @brief Whether there is an encoder.
  /// @return `filters > 0`.
  [[nodiscard]] bool enabled() const noexcept { return filters > 0; }
  /// @brief Input features the planes take.
  /// @return `channels * height * width`.
  [[nodiscard]] std::size_t plane_inputs() const noexcept { return channels * height * width; }
  /// @brief Output rows (no padding, stride 1).
  /// @return `height - kernel + 1`.
  [[nodiscard]] std::size_t out_height() const noexcept { return height - kernel + 1; }
  /// @brief Output columns.
  /// @return `width - kernel + 1`.
  [[nodiscard]] std::size_t out_width() const noexcept { return width - kernel + 1; }
  /// @brief Output positions.
  /// @return `out_height() * out_width()`.
  [[nodiscard]] std::size_t positions() const noexcept { return out_height() * out_width(); }
  /// @brief Weights of one kernel.
  /// @return `channels * kernel * kernel`.
  [[nodiscard]] std::size_t patch() const noexcept { return channels * kernel * kernel; }
  /// @brief Features the encoder writes in place of the planes.
  /// @return `filters * positions()`.
  [[nodiscard]] std::size_t outputs() const noexcept { return filters * positions(); }
  /// @brief Parameters: the kernels and their biases.
  /// @return `filters * (patch() + 1)`, 0 without an encoder.
  [[nodiscard]] std::size_t parameter_count() const noexcept { return enabled() ? filters * (patch() + 1) : 0; }
  /// @brief Checks the shape against the network's input width.
  /// @param inputs The network's input features.
  /// @throws std::invalid_argument if a side is zero, the kernel exceeds a plane or the
  /// planes exceed the input.
  void validate(std::size_t inputs) const {
    if (!enabled()) return;
    if (channels == 0 || height == 0 || width == 0 || kernel == 0) {
      throw std::invalid_argument("ConvSpec: channels, height, width and kernel must be positive");
    }
    if (kernel > height || kernel > width) {
      throw std::invalid_argument("ConvSpec: a kernel of " + std::to_string(kernel) + " does not fit planes of " +
                                  std::to_string(height) + " x " + std::to_string(width));
    }
    if (plane_inputs() > inputs) {
      throw std::invalid_argument("ConvSpec: " + std::to_string(channels) + " planes of " + std::to_string(height) +
                                  " x " + std::to_string(width) + " need " + std::to_string(plane_inputs()) +
                                  " inputs, the network has " + std::to_string(inputs));
    }
  }
  /// @brief Specs compare member by member.
  friend bool operator==(const ConvSpec&, const ConvSpec&) = default;
};

/// @brief A ConvSpec as JSON.
/// @param c The spec.
/// @return `{"channels", "height", "width", "filters", "kernel"}`.
[[nodiscard]] inline nlohmann::json conv_to_json(const ConvSpec& c) {
  return {{"channels", c.channels}, {"height", c.height}, {"width", c.width},
          {"filters", c.filters},   {"kernel", c.kernel}};
}

/// @brief Reads a ConvSpec written by conv_to_json().
/// @param j The JSON object.
/// @return The spec (not validated: that needs the network's inputs).
/// @throws nlohmann::json::exception when a field is missing or malformed.
[[nodiscard]] inline ConvSpec conv_from_json(const nlohmann::json& j) {
  return ConvSpec{.channels = j.at("channels").get<std::size_t>(),
                  .height = j.at("height").get<std::size_t>(),
                  .width = j.at("width").get<std::size_t>(),
                  .filters = j.at("filters").get<std::size_t>(),
                  .kernel = j.at("kernel").get<std::size_t>()};
}

namespace detail {

// Calls run(j, at, column, row) for every kernel row of every patch of a batch of n samples:
// the kernel's k values from row `at` of column j of the planes are the rows `row` to
// `row + k - 1` of the patches' column `column`.
template <class Run>
void for_each_kernel_row(const ConvSpec& c, Eigen::Index n, Run&& run) {
  const auto k = static_cast<Eigen::Index>(c.kernel);
  const auto h = static_cast<Eigen::Index>(c.height);
  const auto w = static_cast<Eigen::Index>(c.width);
  const auto oh = static_cast<Eigen::Index>(c.out_height());
  const auto ow = static_cast<Eigen::Index>(c.out_width());
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index oy = 0; oy < oh; ++oy) {
      for (Eigen::Index ox = 0; ox < ow; ++ox) {
        const Eigen::Index column = (j * oh + oy) * ow + ox;
        Eigen::Index row = 0;
        for (Eigen::Index ch = 0; ch < static_cast<Eigen::Index>(c.channels); ++ch) {
          for (Eigen::Index ky = 0; ky < k; ++ky, row += k) run(j, (ch * h + oy + ky) * w + ox, column, row);
        }
      }
    }
  }
}

}  // namespace detail

/// @brief Gathers the patches of a batch: column `j * positions() + p` holds the planes'
/// values under output position p of sample j, row `(c * kernel + ky) * kernel + kx`.
/// @tparam Scalar float or double.
/// @param c The encoder's shape.
/// @param planes The batch (`inputs x n`; the planes are its first rows).
/// @param patches Receives `patch() x positions() * n` (a view of at least that size).
template <class Scalar>
void gather_patches(const ConvSpec& c, const Eigen::Ref<const Matrix<Scalar>>& planes,
                    Eigen::Ref<Matrix<Scalar>> patches) {
  const auto k = static_cast<Eigen::Index>(c.kernel);
  detail::for_each_kernel_row(c, planes.cols(), [&](Eigen::Index j, Eigen::Index at, Eigen::Index col, Eigen::Index r) {
    std::copy_n(planes.col(j).data() + at, k, patches.col(col).data() + r);
  });
}

/// @brief The adjoint of gather_patches(): adds each patch gradient back onto the planes it
/// was gathered from (a plane cell under several positions sums their gradients).
/// @tparam Scalar float or double.
/// @param c The encoder's shape.
/// @param patches `patch() x positions() * n` gradients with respect to the patches.
/// @param planes Receives `+=` on its first `plane_inputs()` rows (`inputs x n`).
template <class Scalar>
void scatter_patches(const ConvSpec& c, const Eigen::Ref<const Matrix<Scalar>>& patches,
                     Eigen::Ref<Matrix<Scalar>> planes) {
  const auto k = static_cast<Eigen::Index>(c.kernel);
  detail::for_each_kernel_row(c, planes.cols(), [&](Eigen::Index j, Eigen::Index at, Eigen::Index col, Eigen::Index r) {
    const Scalar* from = patches.col(col).data() + r;
    Scalar* to = planes.col(j).data() + at;
    for (Eigen::Index i = 0; i < k; ++i) to[i] += from[i];
  });
}

}  // namespace decpomdp::nn
