// Forward, backward, Adam and clipping allocate nothing once the workspace exists: global
// operator new is counted, and Eigen's own heap allocations are trapped with
// EIGEN_RUNTIME_NO_MALLOC.
#include <atomic>
#include <cstdlib>
#include <new>

#define EIGEN_RUNTIME_NO_MALLOC
namespace {
std::atomic<int> eigen_heap_allocations{0};
}
// Eigen reports a forbidden heap allocation through eigen_assert; count it instead of aborting.
#define eigen_assert(x) ((x) ? static_cast<void>(0) : static_cast<void>(++eigen_heap_allocations))

#include <catch2/catch.hpp>

#include <decpomdp/nn/adam.hpp>
#include <decpomdp/nn/categorical.hpp>
#include <decpomdp/nn/mlp.hpp>

namespace {
std::atomic<long> new_calls{0};
}

void* operator new(std::size_t size) {
  ++new_calls;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace nn = decpomdp::nn;

namespace {

// One policy-gradient training step, as nn_bench times it.
// A recurrent network runs its columns as sequences of 4 steps from a zero state.
template <class Scalar>
void train_step(const nn::Mlp<Scalar>& net, nn::Mlp<Scalar>& target, const nn::Matrix<Scalar>& x,
                nn::MlpWorkspace<Scalar>& ws, nn::Vector<Scalar>& grad, nn::AdamState<Scalar>& adam,
                std::vector<Scalar>& lp, const nn::Matrix<Scalar>& initial, const std::vector<std::uint8_t>& starts) {
  auto logits = net.spec.recurrent > 0 ? nn::forward(net, x, ws, initial, starts) : nn::forward(net, x, ws);
  auto g = nn::output_gradient(ws);
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    const std::span<const Scalar> z(logits.col(j).data(), static_cast<std::size_t>(logits.rows()));
    nn::masked_log_softmax<Scalar>(z, {}, lp);
    nn::log_prob_entropy_gradient<Scalar>(lp, {}, static_cast<int>(j % 3), Scalar(-1), Scalar(0),
                                          std::span<Scalar>(g.col(j).data(), lp.size()));
  }
  grad.setZero();
  nn::backward(net, x, ws, grad);
  nn::clip_by_global_norm(grad, 0.5);
  nn::adam_step(nn::AdamConfig{}, adam, target.parameters, grad);
}

}  // namespace

TEST_CASE("A training step allocates nothing", "[nn][allocation]") {
  decpomdp::Rng rng{1};
  // Large enough that one unsplit product would need heap packing buffers.
  for (std::size_t recurrent : {0, 64}) {
    for (bool norm : {false, true}) {
      for (std::size_t filters : {0, 16}) {  // with an encoder of six 10 x 10 planes
        const nn::MlpSpec spec{.inputs = 700, .hidden = {300, 128}, .outputs = 5, .input_norm = norm,
                               .recurrent = recurrent,
                               .conv = {.channels = 6, .height = 10, .width = 10, .filters = filters, .kernel = 3}};
        auto net = nn::make_mlp<float>(spec, rng);
        nn::MlpWorkspace<float> ws(spec, 300);
        nn::Matrix<float> x = nn::Matrix<float>::Random(700, 300);
        const nn::Matrix<float> initial = nn::Matrix<float>::Zero(64, 75);
        std::vector<std::uint8_t> starts(300, 0);
        nn::Vector<float> grad = nn::Vector<float>::Zero(net.parameters.size());
        nn::AdamState<float> adam(net.parameters.size());
        std::vector<float> lp(5);
        train_step(net, net, x, ws, grad, adam, lp, initial, starts);  // warm-up (nothing should be lazily allocated)

        Eigen::internal::set_is_malloc_allowed(false);
        const long before = new_calls.load();
        for (int i = 0; i < 3; ++i) train_step(net, net, x, ws, grad, adam, lp, initial, starts);
        const long news = new_calls.load() - before;
        Eigen::internal::set_is_malloc_allowed(true);
        INFO("input_norm " << norm << ", recurrent " << recurrent << ", filters " << filters);
        CHECK(news == 0);
        CHECK(eigen_heap_allocations.load() == 0);
      }
    }
  }
}

TEST_CASE("The trap sees an Eigen heap allocation", "[nn][allocation]") {
  // Proves the check above can fail: a plain large product does allocate.
  nn::Matrix<float> a = nn::Matrix<float>::Random(600, 600), b = a, c(600, 600);
  const int before = eigen_heap_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  c.noalias() = a * b;
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(eigen_heap_allocations.load() > before);
}
