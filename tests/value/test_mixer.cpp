// The mixers: VDN's sum, QMIX's value and its gradients against finite differences, and
// QMIX's monotonicity in every agent's utility.
#include <cmath>
#include <cstddef>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/random.hpp>
#include <decpomdp/value/mixer.hpp>

namespace {

namespace nn = decpomdp::nn;
namespace value = decpomdp::value;

nn::Matrix<double> random_matrix(Eigen::Index rows, Eigen::Index cols, decpomdp::Rng& rng) {
  nn::Matrix<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.normal();
  return m;
}

value::Mixer<double> random_qmix(decpomdp::Rng& rng) {
  const value::MixerSpec spec{value::Mixing::qmix, /*agents=*/3, /*state_size=*/4, /*embed=*/5, /*hypernet_hidden=*/6};
  value::Mixer<double> m = value::make_mixer<double>(spec, rng);
  // Non-zero biases too, so that every block's gradient is exercised.
  for (auto& net : m.nets) net.parameters += 0.3 * random_matrix(net.parameters.size(), 1, rng);
  return m;
}

// L = sum_j c_j Q_tot_j, the loss whose gradient mix_backward computes for dL/dQ_tot = c.
double weighted_total(const value::Mixer<double>& m, const nn::Matrix<double>& q, const nn::Matrix<double>& s,
                      const nn::Vector<double>& c) {
  value::MixerWorkspace<double> ws;
  nn::Vector<double> total;
  value::mix(m, q, s, ws, total);
  return c.dot(total);
}

}  // namespace

TEST_CASE("VDN's team value is the sum of the utilities and passes the gradient on unchanged", "[value][mixer]") {
  decpomdp::Rng rng(3);
  decpomdp::Rng unused(0);
  const auto m = value::make_mixer<double>({value::Mixing::vdn, 3, 0}, unused);
  CHECK(m.nets.empty());
  const nn::Matrix<double> q = random_matrix(3, 4, rng), s(0, 4);
  value::MixerWorkspace<double> ws;
  nn::Vector<double> total;
  value::mix(m, q, s, ws, total);
  for (Eigen::Index j = 0; j < 4; ++j) CHECK(total[j] == Approx(q.col(j).sum()));
  const nn::Vector<double> c = random_matrix(4, 1, rng);
  std::vector<nn::Vector<double>> grads;
  value::mix_backward(m, q, s, c, ws, grads);
  for (Eigen::Index j = 0; j < 4; ++j) {
    for (Eigen::Index a = 0; a < 3; ++a) CHECK(ws.agent_gradient(a, j) == c[j]);
  }
}

TEST_CASE("QMIX's gradients match finite differences", "[value][mixer]") {
  decpomdp::Rng rng(11);
  value::Mixer<double> m = random_qmix(rng);
  const nn::Matrix<double> q0 = random_matrix(3, 7, rng), s = random_matrix(4, 7, rng);
  const nn::Vector<double> c = random_matrix(7, 1, rng);
  value::MixerWorkspace<double> ws;
  nn::Vector<double> total;
  value::mix(m, q0, s, ws, total);
  std::vector<nn::Vector<double>> grads;
  value::mix_backward(m, q0, s, c, ws, grads);
  REQUIRE(grads.size() == 4);
  const double h = 1e-6;
  // With respect to each utility.
  for (Eigen::Index i = 0; i < q0.size(); ++i) {
    nn::Matrix<double> up = q0, down = q0;
    up.data()[i] += h;
    down.data()[i] -= h;
    const double numeric = (weighted_total(m, up, s, c) - weighted_total(m, down, s, c)) / (2 * h);
    CHECK(ws.agent_gradient.data()[i] == Approx(numeric).margin(1e-7).epsilon(1e-5));
  }
  // With respect to every parameter of every hypernetwork.
  for (std::size_t k = 0; k < m.nets.size(); ++k) {
    INFO("hypernetwork " << k);
    for (Eigen::Index i = 0; i < m.nets[k].parameters.size(); ++i) {
      const double keep = m.nets[k].parameters[i];
      m.nets[k].parameters[i] = keep + h;
      const double plus = weighted_total(m, q0, s, c);
      m.nets[k].parameters[i] = keep - h;
      const double minus = weighted_total(m, q0, s, c);
      m.nets[k].parameters[i] = keep;
      CHECK(grads[k][i] == Approx((plus - minus) / (2 * h)).margin(1e-7).epsilon(1e-5));
    }
  }
}

TEST_CASE("QMIX's team value never falls when one agent's utility rises", "[value][mixer]") {
  decpomdp::Rng rng(5);
  const value::Mixer<double> m = random_qmix(rng);
  const nn::Matrix<double> q = random_matrix(3, 64, rng), s = random_matrix(4, 64, rng);
  value::MixerWorkspace<double> ws;
  nn::Vector<double> base;
  value::mix(m, q, s, ws, base);
  std::vector<nn::Vector<double>> grads;
  value::mix_backward(m, q, s, nn::Vector<double>::Ones(64), ws, grads);
  CHECK((ws.agent_gradient.array() >= 0.0).all());
  for (Eigen::Index a = 0; a < 3; ++a) {
    nn::Matrix<double> raised = q;
    raised.row(a).array() += 0.5 + 2.0 * random_matrix(1, 64, rng).array().abs();
    nn::Vector<double> higher;
    value::mix(m, raised, s, ws, higher);
    CHECK((higher.array() >= base.array()).all());
  }
  // The same state and utilities give a different value in another state: QMIX conditions on it.
  nn::Vector<double> elsewhere;
  value::mix(m, q, random_matrix(4, 64, rng), ws, elsewhere);
  CHECK((elsewhere - base).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("A QMIX mixer needs a global state", "[value][mixer]") {
  decpomdp::Rng rng(1);
  CHECK_THROWS_WITH(value::make_mixer<float>({value::Mixing::qmix, 2, 0}, rng), Catch::Contains("global state"));
  CHECK_THROWS_WITH(value::make_mixer<float>({value::Mixing::vdn, 0, 0}, rng), Catch::Contains("no agents"));
}
