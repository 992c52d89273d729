// Throughput of one MLP on one thread: inference (forward) and a policy-gradient training
// step (forward, masked log-softmax, -mean(advantage * log p(action)), backward, Adam).
//
//   nn_bench [--in 256] [--hidden 128,128] [--out 5] [--batch 128] [--activation tanh]
//            [--layer-norm] [--conv C,H,W,F] [--seconds 0.4] [--repeats 5]
//
// Prints one JSON object: forward_samples_per_s and train_samples_per_s (medians over the
// repeats), the GFLOP/s they amount to, and gemm_gflop_per_s, the machine's single-thread
// float GEMM rate through Eigen (512 x 512 x 512) measured in the same run, for reference.
// bench/nn_bench_torch.py runs the same network and step in PyTorch.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <decpomdp/nn.hpp>
#include <decpomdp/reflect.hpp>

namespace nn = decpomdp::nn;

namespace {

using Clock = std::chrono::steady_clock;

// Runs `step` repeatedly for about `seconds`; returns calls per second.
template <class F>
double rate(F&& step, double seconds) {
  std::size_t calls = 0;
  const auto start = Clock::now();
  double elapsed = 0.0;
  do {
    for (int i = 0; i < 4; ++i) step();
    calls += 4;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  } while (elapsed < seconds);
  return static_cast<double>(calls) / elapsed;
}

template <class F>
double median_rate(F&& step, double seconds, int repeats) {
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) rates.push_back(rate(step, seconds));
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"MLP forward and training-step throughput on one thread"};
  std::size_t inputs = 256, outputs = 5, batch = 128;
  std::string hidden_text = "128,128", activation_text = "tanh", conv_text;
  bool layer_norm = false;
  double seconds = 0.4;
  int repeats = 5;
  app.add_option("--in", inputs, "input features")->check(CLI::PositiveNumber);
  app.add_option("--hidden", hidden_text, "hidden layer widths, comma-separated");
  app.add_option("--out", outputs, "actions (output logits)")->check(CLI::PositiveNumber);
  app.add_option("--batch", batch, "samples per pass")->check(CLI::PositiveNumber);
  app.add_option("--activation", activation_text, "tanh, relu or identity");
  app.add_flag("--layer-norm", layer_norm, "LayerNorm on the inputs");
  app.add_option("--conv", conv_text,
                 "a convolutional encoder (3 x 3 kernels) of the input's first planes: CHANNELS,HEIGHT,WIDTH,FILTERS");
  app.add_option("--seconds", seconds, "seconds per measurement")->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "measurements (the median is reported)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  nn::MlpSpec spec;
  try {
    decpomdp::reflect::parse_value("hidden", hidden_text, spec.hidden);
    decpomdp::reflect::parse_value("activation", activation_text, spec.activation);
    spec.inputs = inputs;
    spec.outputs = outputs;
    spec.input_norm = layer_norm;
    spec.output_gain = 0.01;
    if (!conv_text.empty()) {
      std::vector<std::size_t> conv;
      decpomdp::reflect::parse_value("conv", conv_text, conv);
      if (conv.size() != 4) {
        throw std::invalid_argument("--conv: expected CHANNELS,HEIGHT,WIDTH,FILTERS, got " + conv_text);
      }
      spec.conv = {.channels = conv[0], .height = conv[1], .width = conv[2], .filters = conv[3], .kernel = 3};
    }
    spec.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nn_bench: %s\n", e.what());
    return 1;
  }

  decpomdp::Rng rng{1};
  nn::Mlp<float> net = nn::make_mlp<float>(spec, rng);
  const auto n = static_cast<Eigen::Index>(batch);
  nn::Matrix<float> x(static_cast<Eigen::Index>(inputs), n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < x.rows(); ++i) x(i, j) = static_cast<float>(rng.normal());
  }
  std::vector<int> actions(batch);
  std::vector<float> advantages(batch);
  for (std::size_t j = 0; j < batch; ++j) {
    actions[j] = static_cast<int>(rng.uniform_int(outputs));
    advantages[j] = static_cast<float>(rng.normal());
  }
  nn::MlpWorkspace<float> ws(spec, batch);
  nn::Vector<float> grad = nn::Vector<float>::Zero(net.parameters.size());
  nn::AdamState<float> adam(net.parameters.size());
  const nn::AdamConfig adam_config{.learning_rate = 1e-4};
  std::vector<float> log_probs(outputs);
  float sink = 0.0f;

  auto forward_step = [&] { sink += nn::forward(net, x, ws)(0, 0); };
  auto train_step = [&] {
    auto logits = nn::forward(net, x, ws);
    auto dlogits = nn::output_gradient(ws);
    const float scale = 1.0f / static_cast<float>(batch);
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto col = static_cast<std::size_t>(j);
      nn::masked_log_softmax<float>(std::span<const float>(logits.col(j).data(), outputs), {}, log_probs);
      // d/dlogits of -advantage * log p(action) / batch
      nn::log_prob_entropy_gradient<float>(log_probs, {}, actions[col], -advantages[col] * scale, 0.0f,
                                           std::span<float>(dlogits.col(j).data(), outputs));
    }
    grad.setZero();
    nn::backward(net, x, ws, grad);
    nn::adam_step(adam_config, adam, net.parameters, grad);
  };
  forward_step();
  train_step();

  const double forward_rate = median_rate(forward_step, seconds, repeats) * static_cast<double>(batch);
  const double train_rate = median_rate(train_step, seconds, repeats) * static_cast<double>(batch);

  // FLOPs per sample: 2 per weight forward (an encoder's kernels once per position); backward
  // adds 2 per weight for the weight gradient and 2 per weight for the input gradient, except
  // at the bottom of the network without a LayerNorm beneath it.
  const double kernel_weights = static_cast<double>(spec.conv.filters * spec.conv.patch() * spec.conv.positions());
  double forward_flops = 2.0 * kernel_weights;
  double backward_flops = (layer_norm ? 4.0 : 2.0) * kernel_weights;
  for (std::size_t l = 0; l < spec.layer_count(); ++l) {
    const double w = static_cast<double>(spec.layer_inputs(l) * spec.layer_outputs(l));
    forward_flops += 2.0 * w;
    backward_flops += (l == 0 && !layer_norm && !spec.conv.enabled() ? 2.0 : 4.0) * w;
  }

  const Eigen::Index g = 512;
  nn::Matrix<float> a = nn::Matrix<float>::Random(g, g), b = nn::Matrix<float>::Random(g, g),
                    c = nn::Matrix<float>::Zero(g, g);
  const double gemm_rate = median_rate([&] { c.noalias() += a * b; }, seconds, repeats) * 2.0 * g * g * g;

  const nlohmann::json out = {
      {"in", inputs},
      {"hidden", spec.hidden},
      {"out", outputs},
      {"batch", batch},
      {"activation", std::string(nn::to_string(spec.activation))},
      {"layer_norm", layer_norm},
      {"conv", spec.conv.enabled() ? nn::conv_to_json(spec.conv) : nlohmann::json()},
      {"threads", 1},
      {"forward_samples_per_s", forward_rate},
      {"train_samples_per_s", train_rate},
      {"forward_gflop_per_s", forward_rate * forward_flops / 1e9},
      {"train_gflop_per_s", train_rate * (forward_flops + backward_flops) / 1e9},
      {"gemm_gflop_per_s", gemm_rate / 1e9},
      {"checksum", static_cast<double>(sink + c(0, 0))},
  };
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
