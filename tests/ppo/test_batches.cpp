// PPO's steps between collection and the gradient (ppo/batches.hpp) on small hand-made rollouts.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/ppo/batches.hpp>

namespace ppo = decpomdp::ppo;
namespace nn = decpomdp::nn;

namespace {

// T steps of E environments with A agents, K = 2 actions, one-row inputs holding the index.
ppo::Rollout numbered(std::size_t steps, std::size_t agents, std::size_t envs, std::size_t recurrent) {
  ppo::Rollout r;
  r.allocate(steps, envs, agents, 2, 1, 1, recurrent, 0);
  for (std::size_t i = 0; i < r.size(); ++i) {
    r.actor_inputs(0, static_cast<Eigen::Index>(i)) = static_cast<float>(i);
    r.critic_inputs(0, static_cast<Eigen::Index>(i)) = -static_cast<float>(i);
    r.actions[i] = static_cast<int>(i % 2);
    r.advantages[i] = static_cast<float>(i * i % 7);
    r.returns[i] = static_cast<float>(i % 5);
    r.estimates[i] = static_cast<float>(i % 5) + (i % 2 == 0 ? 0.5f : -0.5f);
    if (recurrent > 0) {
      r.memory.col(static_cast<Eigen::Index>(i)).setConstant(static_cast<float>(i));
      r.starts[i] = i % 3 == 0 ? 1 : 0;
    }
  }
  return r;
}

ppo::Actors actors(std::size_t agents, bool share) {
  decpomdp::Rng init{1};
  ppo::Spaces s{agents, 1, 1, 2, std::vector<std::size_t>(agents, 2)};
  return ppo::Actors(s, share, false, nn::MlpSpec{.hidden = {4}}, init);
}

}  // namespace

TEST_CASE("A network group's samples and sequences follow the rollout's order", "[ppo][batches]") {
  const ppo::Rollout r = numbered(4, 2, 3, 0);  // sample (t * 2 + a) * 3 + e
  std::vector<std::size_t> samples, sequences;
  ppo::group_samples(r, actors(2, false), 1, 2, samples, sequences);
  CHECK(samples == std::vector<std::size_t>{3, 4, 5, 9, 10, 11, 15, 16, 17, 21, 22, 23});  // agent 1 only
  CHECK(sequences == std::vector<std::size_t>{3, 4, 5, 15, 16, 17});  // steps 0 and 2 start them
  ppo::group_samples(r, actors(2, true), 0, 1, samples, sequences);
  CHECK(samples.size() == r.size());
  CHECK(sequences == samples);
}

TEST_CASE("Targets are the returns on the critic's scale and advantages are standardised", "[ppo][batches]") {
  ppo::Rollout r = numbered(3, 1, 4, 0);
  const std::vector<std::size_t> samples{0, 2, 5, 7, 11};
  ppo::ValueNormalizer norm;
  std::vector<float> scratch;
  ppo::write_targets_and_advantages(r, samples, norm, true, true, scratch);
  double mean = 0.0, squares = 0.0;
  for (std::size_t i : samples) {
    CHECK(r.targets[i] == Approx(norm.normalize(r.returns[i])));
    mean += r.advantages[i];
    squares += r.advantages[i] * r.advantages[i];
  }
  mean /= 5.0;
  CHECK(mean == Approx(0.0).margin(1e-6));
  CHECK(std::sqrt(squares / 5.0 - mean * mean) == Approx(1.0).epsilon(1e-5));
  CHECK(r.advantages[1] == 1.0f);  // samples of other groups stay as they were
  // Without learning the scale or standardising: the fresh normaliser's identity, raw advantages.
  ppo::Rollout raw = numbered(3, 1, 4, 0);
  ppo::ValueNormalizer fresh;
  ppo::write_targets_and_advantages(raw, samples, fresh, false, false, scratch);
  for (std::size_t i : samples) {
    CHECK(raw.targets[i] == Approx(raw.returns[i]));
    CHECK(raw.advantages[i] == static_cast<float>(i * i % 7));
  }
}

TEST_CASE("A minibatch holds its sequences time-major inside each shard", "[ppo][batches]") {
  // 4 steps, 1 agent, 4 environments; sequences of L = 2 steps; shards of 4 columns (2 sequences).
  const ppo::Rollout r = numbered(4, 1, 4, 3);
  const std::vector<std::size_t> picked{9, 1, 2};  // step 2 env 1; step 0 envs 1 and 2
  ppo::Minibatch m;
  m.allocate(6, 2, 1, 1, 3, 0);
  ppo::gather_sequences(r, picked, 2, 4, m);
  // Shard 0: sequences 9 and 1, columns t * 2 + s; shard 1: sequence 2 alone, columns 4 + t.
  const std::vector<float> expected{9, 1, 13, 5, 2, 6};
  for (std::size_t j = 0; j < 6; ++j) {
    const auto i = static_cast<std::size_t>(expected[j]);
    CHECK(m.actor_inputs(0, static_cast<Eigen::Index>(j)) == expected[j]);
    CHECK(m.critic_inputs(0, static_cast<Eigen::Index>(j)) == -expected[j]);
    CHECK(m.actions[j] == r.actions[i]);
    CHECK(m.advantages[j] == r.advantages[i]);
    CHECK(m.starts[j] == r.starts[i]);
  }
  // Each sequence enters with the state recorded at its first step.
  CHECK(m.memory(0, 0) == 9.0f);
  CHECK(m.memory(0, 1) == 1.0f);
  CHECK(m.memory(0, 2) == 2.0f);
}

TEST_CASE("Explained variance is 1 for exact values and 0 for a constant guess", "[ppo][batches]") {
  ppo::Rollout r = numbered(2, 1, 5, 0);
  r.estimates = r.returns;
  CHECK(ppo::explained_variance(r) == Approx(1.0));
  const float mean = std::accumulate(r.returns.begin(), r.returns.end(), 0.0f) / static_cast<float>(r.size());
  std::fill(r.estimates.begin(), r.estimates.end(), mean);
  CHECK(ppo::explained_variance(r) == Approx(0.0).margin(1e-6));
  std::fill(r.returns.begin(), r.returns.end(), 2.0f);
  CHECK(ppo::explained_variance(r) == 0.0);  // returns that do not vary
}
