// Every layer's backward pass against central finite differences, in double precision.
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/nn/categorical.hpp>
#include <decpomdp/nn/gemm.hpp>
#include <decpomdp/nn/mlp.hpp>

namespace nn = decpomdp::nn;
using Mat = nn::Matrix<double>;
using Vec = nn::Vector<double>;

namespace {

Mat random_matrix(Eigen::Index rows, Eigen::Index cols, decpomdp::Rng& rng) {
  Mat m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = rng.normal();
  }
  return m;
}

// L = sum(weights .* net(x)): its gradient with respect to the output is `weights`.
double loss(const nn::Mlp<double>& net, const Mat& x, const Mat& weights) {
  nn::MlpWorkspace<double> ws(net.spec, static_cast<std::size_t>(x.cols()));
  const Mat y = nn::forward(net, x, ws);
  return (y.array() * weights.array()).sum();
}

// Compares backward() with central differences for every parameter and every input.
void check_gradients(const nn::MlpSpec& spec, std::uint64_t seed) {
  decpomdp::Rng rng{seed};
  nn::Mlp<double> net = nn::make_mlp<double>(spec, rng);
  // Non-trivial LayerNorm parameters and biases, so their gradients are exercised.
  for (Eigen::Index i = 0; i < net.parameters.size(); ++i) net.parameters[i] += 0.1 * rng.normal();
  const Eigen::Index batch = 3;
  const Mat x = random_matrix(static_cast<Eigen::Index>(spec.inputs), batch, rng);
  const Mat weights = random_matrix(static_cast<Eigen::Index>(spec.outputs), batch, rng);

  nn::MlpWorkspace<double> ws(spec, 8);
  nn::forward(net, x, ws);
  nn::output_gradient(ws) = weights;
  Vec grad = Vec::Zero(net.parameters.size());
  Mat input_grad;
  nn::backward(net, x, ws, grad, &input_grad);

  const double h = 1e-6;
  for (Eigen::Index k = 0; k < net.parameters.size(); ++k) {
    nn::Mlp<double> plus = net, minus = net;
    plus.parameters[k] += h;
    minus.parameters[k] -= h;
    const double numeric = (loss(plus, x, weights) - loss(minus, x, weights)) / (2 * h);
    INFO("parameter " << k << " of " << net.parameters.size());
    REQUIRE(grad[k] == Approx(numeric).epsilon(1e-6).margin(1e-7));
  }
  REQUIRE(input_grad.rows() == x.rows());
  REQUIRE(input_grad.cols() == x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      Mat xp = x, xm = x;
      xp(i, j) += h;
      xm(i, j) -= h;
      const double numeric = (loss(net, xp, weights) - loss(net, xm, weights)) / (2 * h);
      INFO("input " << i << ", column " << j);
      REQUIRE(input_grad(i, j) == Approx(numeric).epsilon(1e-6).margin(1e-7));
    }
  }
}

}  // namespace

TEST_CASE("Linear layer backward matches finite differences", "[nn][gradient]") {
  check_gradients({.inputs = 5, .hidden = {}, .outputs = 4, .activation = nn::Activation::identity}, 1);
}

TEST_CASE("Tanh layers backward matches finite differences", "[nn][gradient]") {
  check_gradients({.inputs = 5, .hidden = {7, 6}, .outputs = 4, .activation = nn::Activation::tanh}, 2);
}

TEST_CASE("ReLU layers backward matches finite differences", "[nn][gradient]") {
  check_gradients({.inputs = 5, .hidden = {9, 8}, .outputs = 3, .activation = nn::Activation::relu}, 3);
}

TEST_CASE("LayerNorm on the inputs backward matches finite differences", "[nn][gradient]") {
  check_gradients({.inputs = 6, .hidden = {}, .outputs = 3, .activation = nn::Activation::identity, .input_norm = true},
                  4);
  check_gradients({.inputs = 6, .hidden = {5}, .outputs = 2, .activation = nn::Activation::tanh, .input_norm = true}, 5);
  // Wider than the norm's 16 summing lanes, with a tail: 16 + 5.
  check_gradients({.inputs = 21, .hidden = {4}, .outputs = 2, .activation = nn::Activation::tanh, .input_norm = true},
                  6);
}

namespace {

// A recurrent network over 3 sequences of 4 steps, with episode starts inside two of them.
struct SequenceCase {
  Mat x, initial, weights;
  std::vector<std::uint8_t> starts;
};

double sequence_loss(const nn::Mlp<double>& net, const SequenceCase& c, const Mat& x, const Mat& initial) {
  nn::MlpWorkspace<double> ws(net.spec, static_cast<std::size_t>(x.cols()));
  const Mat y = nn::forward(net, x, ws, initial, c.starts);
  return (y.array() * c.weights.array()).sum();
}

void check_recurrent_gradients(const nn::MlpSpec& spec, std::uint64_t seed) {
  decpomdp::Rng rng{seed};
  nn::Mlp<double> net = nn::make_mlp<double>(spec, rng);
  for (Eigen::Index i = 0; i < net.parameters.size(); ++i) net.parameters[i] += 0.1 * rng.normal();
  const Eigen::Index sequences = 3, steps = 4, n = sequences * steps;
  SequenceCase c{random_matrix(static_cast<Eigen::Index>(spec.inputs), n, rng),
                 random_matrix(static_cast<Eigen::Index>(spec.recurrent), sequences, rng),
                 random_matrix(static_cast<Eigen::Index>(spec.outputs), n, rng), std::vector<std::uint8_t>(12, 0)};
  c.starts[0 * sequences + 1] = 1;  // sequence 1 starts an episode at its first step
  c.starts[2 * sequences + 2] = 1;  // sequence 2 starts one at step 2

  nn::MlpWorkspace<double> ws(spec, static_cast<std::size_t>(n));
  nn::forward(net, c.x, ws, c.initial, c.starts);
  nn::output_gradient(ws) = c.weights;
  Vec grad = Vec::Zero(net.parameters.size());
  Mat input_grad;
  nn::backward(net, c.x, ws, grad, &input_grad);

  const double h = 1e-6;
  for (Eigen::Index k = 0; k < net.parameters.size(); ++k) {
    nn::Mlp<double> plus = net, minus = net;
    plus.parameters[k] += h;
    minus.parameters[k] -= h;
    const double numeric = (sequence_loss(plus, c, c.x, c.initial) - sequence_loss(minus, c, c.x, c.initial)) / (2 * h);
    INFO("parameter " << k << " of " << net.parameters.size());
    REQUIRE(grad[k] == Approx(numeric).epsilon(1e-6).margin(1e-7));
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < c.x.rows(); ++i) {
      Mat xp = c.x, xm = c.x;
      xp(i, j) += h;
      xm(i, j) -= h;
      const double numeric = (sequence_loss(net, c, xp, c.initial) - sequence_loss(net, c, xm, c.initial)) / (2 * h);
      INFO("input " << i << ", column " << j);
      REQUIRE(input_grad(i, j) == Approx(numeric).epsilon(1e-6).margin(1e-7));
    }
  }
}

}  // namespace

TEST_CASE("A GRU's backward pass through time matches finite differences", "[nn][gradient][recurrent]") {
  check_recurrent_gradients({.inputs = 5, .hidden = {}, .outputs = 3, .recurrent = 4}, 11);
  check_recurrent_gradients(
      {.inputs = 6, .hidden = {5}, .outputs = 2, .activation = nn::Activation::tanh, .input_norm = true, .recurrent = 3},
      12);
}

TEST_CASE("A convolutional encoder's backward pass matches finite differences", "[nn][gradient][conv]") {
  // Two 4 x 5 planes and three more inputs; 3 x 3 kernels give 2 x 3 positions.
  const nn::ConvSpec conv{.channels = 2, .height = 4, .width = 5, .filters = 3, .kernel = 3};
  check_gradients({.inputs = 43, .hidden = {6}, .outputs = 3, .activation = nn::Activation::tanh, .input_norm = true,
                   .conv = conv},
                  21);
  check_gradients({.inputs = 40, .hidden = {}, .outputs = 2, .activation = nn::Activation::relu, .conv = conv}, 22);
  check_recurrent_gradients({.inputs = 41, .hidden = {}, .outputs = 3, .activation = nn::Activation::tanh,
                             .recurrent = 4, .conv = conv},
                            23);
}

TEST_CASE("A convolutional encoder applies each kernel at every position of the planes", "[nn][conv]") {
  decpomdp::Rng rng{24};
  const nn::ConvSpec conv{.channels = 2, .height = 4, .width = 4, .filters = 2, .kernel = 2};
  const nn::MlpSpec spec{
      .inputs = 34, .hidden = {}, .outputs = 1, .activation = nn::Activation::identity, .conv = conv};
  REQUIRE(spec.encoded_inputs() == 2 * 9 + 2);
  nn::Mlp<double> net = nn::make_mlp<double>(spec, rng);
  for (Eigen::Index i = 0; i < net.parameters.size(); ++i) net.parameters[i] = rng.normal();
  const Mat x = random_matrix(34, 2, rng);
  nn::MlpWorkspace<double> ws(spec, 2);
  nn::forward(net, x, ws);
  const auto w = net.conv_weight(net.parameters);
  const auto b = net.conv_bias(net.parameters);
  for (Eigen::Index j = 0; j < 2; ++j) {
    for (int f = 0; f < 2; ++f) {
      for (int oy = 0; oy < 3; ++oy) {
        for (int ox = 0; ox < 3; ++ox) {
          double expected = b[f];
          for (int ch = 0; ch < 2; ++ch) {
            for (int ky = 0; ky < 2; ++ky) {
              for (int kx = 0; kx < 2; ++kx) {
                expected += w(f, (ch * 2 + ky) * 2 + kx) * x(ch * 16 + (oy + ky) * 4 + ox + kx, j);
              }
            }
          }
          INFO("column " << j << ", filter " << f << ", position " << oy << ", " << ox);
          CHECK(ws.encoded((oy * 3 + ox) * 2 + f, j) == Approx(expected).epsilon(1e-12));
        }
      }
    }
    // The inputs after the planes pass through unchanged.
    CHECK(ws.encoded(18, j) == x(32, j));
    CHECK(ws.encoded(19, j) == x(33, j));
  }
}

TEST_CASE("A network spec with an encoder survives JSON and is checked against its inputs", "[nn][conv]") {
  const nn::MlpSpec spec{.inputs = 40, .hidden = {8}, .outputs = 3, .recurrent = 4,
                         .conv = {.channels = 2, .height = 4, .width = 5, .filters = 3, .kernel = 3}};
  CHECK(nn::spec_from_json(nn::spec_to_json(spec)) == spec);
  CHECK_FALSE(nn::spec_to_json(nn::MlpSpec{.inputs = 4, .hidden = {}, .outputs = 2}).contains("conv"));
  nn::MlpSpec too_few = spec;
  too_few.inputs = 39;
  CHECK_THROWS_WITH(too_few.validate(), Catch::Contains("need 40 inputs, the network has 39"));
  nn::MlpSpec wide_kernel = spec;
  wide_kernel.conv.kernel = 5;
  CHECK_THROWS_WITH(wide_kernel.validate(), Catch::Contains("a kernel of 5 does not fit planes of 4 x 5"));
}

TEST_CASE("A GRU's state carries over steps and restarts at an episode start", "[nn][recurrent]") {
  decpomdp::Rng rng{13};
  const nn::MlpSpec spec{.inputs = 4, .hidden = {6}, .outputs = 2, .recurrent = 5};
  const auto net = nn::make_mlp<double>(spec, rng);
  const Mat x = random_matrix(4, 3, rng);  // one sequence of three steps
  const Mat initial = random_matrix(5, 1, rng);
  nn::MlpWorkspace<double> ws(spec, 3);
  const Mat together = nn::forward(net, x, ws, initial, std::vector<std::uint8_t>{0, 0, 0});
  // Step by step, feeding each step's state into the next, gives the same outputs.
  Mat state = initial;
  for (Eigen::Index t = 0; t < 3; ++t) {
    const Mat y = nn::forward(net, x.col(t), ws, state, std::vector<std::uint8_t>{0});
    CHECK((y - together.col(t)).cwiseAbs().maxCoeff() < 1e-12);
    state = ws.gru.outputs.leftCols(1);
  }
  // The same sequence from another entering state differs at its first step...
  const Mat other = nn::forward(net, x, ws, Mat::Zero(5, 1), std::vector<std::uint8_t>{0, 0, 0});
  CHECK((other.col(0) - together.col(0)).cwiseAbs().maxCoeff() > 1e-6);
  // ...but not when an episode starts there: the entering state is then zero.
  const Mat restarted = nn::forward(net, x, ws, initial, std::vector<std::uint8_t>{1, 0, 0});
  CHECK((restarted - other).cwiseAbs().maxCoeff() < 1e-12);
  CHECK_THROWS_WITH(nn::forward(net, x, ws), Catch::Contains("needs the state entering"));
}

TEST_CASE("LayerNorm gives a column the same bits wherever it sits in a batch", "[nn]") {
  decpomdp::Rng rng{9};
  const nn::MlpSpec spec{.inputs = 37, .hidden = {8}, .outputs = 3, .input_norm = true};
  const auto net = nn::make_mlp<float>(spec, rng);
  nn::Matrix<float> x(37, 6);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) x(i, j) = static_cast<float>(3.0 * rng.normal() + 1.0);
  }
  nn::MlpWorkspace<float> ws(spec, 6);
  nn::forward(net, x, ws);
  const nn::Matrix<float> batch_norm = ws.norm_out.leftCols(6);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    nn::forward(net, x.col(j), ws);
    CHECK(ws.norm_out.col(0) == batch_norm.col(j));  // exact: each column is summed in one fixed order
  }
}

TEST_CASE("Backward accumulates into the gradient it is given", "[nn][gradient]") {
  decpomdp::Rng rng{6};
  const nn::MlpSpec spec{.inputs = 4, .hidden = {5}, .outputs = 2};
  const auto net = nn::make_mlp<double>(spec, rng);
  const Mat x = random_matrix(4, 3, rng);
  nn::MlpWorkspace<double> ws(spec, 3);
  nn::forward(net, x, ws);
  nn::output_gradient(ws).setOnes();
  Vec once = Vec::Zero(net.parameters.size());
  nn::backward(net, x, ws, once);
  Vec twice = once;
  nn::forward(net, x, ws);
  nn::output_gradient(ws).setOnes();
  nn::backward(net, x, ws, twice);
  CHECK((twice - 2 * once).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("A batch's columns are independent samples", "[nn]") {
  decpomdp::Rng rng{7};
  const nn::MlpSpec spec{.inputs = 6, .hidden = {8}, .outputs = 3, .input_norm = true};
  const auto net = nn::make_mlp<double>(spec, rng);
  const Mat x = random_matrix(6, 5, rng);
  nn::MlpWorkspace<double> ws(spec, 5);
  const Mat all = nn::forward(net, x, ws);
  for (Eigen::Index j = 0; j < 5; ++j) {
    const Mat one = nn::forward(net, x.col(j), ws);
    CHECK((one - all.col(j)).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("gemm_add splits large products without changing them", "[nn][gemm]") {
  decpomdp::Rng rng{8};
  // Larger than one block in every dimension (blocks are 256 x 256, depth 64 for double).
  const Mat a = random_matrix(300, 200, rng);
  const Mat b = random_matrix(200, 270, rng);
  const Mat c0 = random_matrix(300, 270, rng);
  const Mat expected = c0 + a * b;
  Mat c = c0;
  nn::gemm_add<false, false, double>(c, a, b);
  CHECK((c - expected).cwiseAbs().maxCoeff() < 1e-9);
  const Mat at = a.transpose();
  const Mat bt = b.transpose();
  c = c0;
  nn::gemm_add<true, false, double>(c, at, b);
  CHECK((c - expected).cwiseAbs().maxCoeff() < 1e-9);
  c = c0;
  nn::gemm_add<false, true, double>(c, a, bt);
  CHECK((c - expected).cwiseAbs().maxCoeff() < 1e-9);
  c = c0;
  nn::gemm_add<true, true, double>(c, at, bt);
  CHECK((c - expected).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("Masked categorical log-prob and entropy gradients match finite differences", "[nn][gradient]") {
  decpomdp::Rng rng{9};
  const std::vector<std::uint8_t> mask{1, 0, 1, 1, 0, 1};
  std::vector<double> logits(6);
  for (double& z : logits) z = rng.normal();
  const int action = 3;
  const double wl = 0.7, we = -0.3;
  auto objective = [&](const std::vector<double>& z) {
    std::vector<double> lp(6);
    nn::masked_log_softmax<double>(z, mask, lp);
    return wl * lp[action] + we * nn::entropy<double>(lp, mask);
  };
  std::vector<double> lp(6), grad(6);
  nn::masked_log_softmax<double>(logits, mask, lp);
  nn::log_prob_entropy_gradient<double>(lp, mask, action, wl, we, grad);
  for (std::size_t i = 0; i < 6; ++i) {
    auto plus = logits, minus = logits;
    plus[i] += 1e-6;
    minus[i] -= 1e-6;
    const double numeric = (objective(plus) - objective(minus)) / 2e-6;
    INFO("logit " << i);
    CHECK(grad[i] == Approx(numeric).epsilon(1e-6).margin(1e-8));
  }
  CHECK(grad[1] == 0.0);
  CHECK(grad[4] == 0.0);
}
