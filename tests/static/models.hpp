// Small types that model (or nearly model) the concepts, shared by the compile-only checks.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>

#include <decpomdp/algorithm.hpp>
#include <decpomdp/concepts.hpp>
#include <decpomdp/ppo/stats.hpp>
#include <decpomdp/reward.hpp>

namespace models {

struct World {
  int cells = 4;
};

// Environment: every part present.
struct GoodEnv {
  std::size_t num_agents() const { return 2; }
  std::size_t observation_size() const { return 3; }
  std::size_t state_size() const { return 6; }
  std::size_t action_count(std::size_t) const { return 2; }
  void reset(std::uint64_t, std::span<float>) {}
  decpomdp::StepOutcome step(std::span<const int>, std::span<float>, std::span<float>) { return {}; }
  void state(std::span<float>) const {}
};

// The most common mistake: no global state.
struct EnvWithoutState {
  std::size_t num_agents() const { return 2; }
  std::size_t observation_size() const { return 3; }
  std::size_t state_size() const { return 6; }
  std::size_t action_count(std::size_t) const { return 2; }
  void reset(std::uint64_t, std::span<float>) {}
  decpomdp::StepOutcome step(std::span<const int>, std::span<float>, std::span<float>) { return {}; }
};

// step returns bool instead of StepOutcome.
struct EnvWithBoolStep {
  std::size_t num_agents() const { return 2; }
  std::size_t observation_size() const { return 3; }
  std::size_t state_size() const { return 6; }
  std::size_t action_count(std::size_t) const { return 2; }
  void reset(std::uint64_t, std::span<float>) {}
  bool step(std::span<const int>, std::span<float>, std::span<float>) { return false; }
  void state(std::span<float>) const {}
};

struct MaskedEnv : GoodEnv {
  std::size_t max_action_count() const { return 2; }
  void action_mask(std::span<std::uint8_t>) const {}
};

struct GoodAgent {
  using state_type = int;
  std::size_t action_count() const { return 3; }
  int propose(int s, int a) const { return s + a; }
};

struct AgentWithoutPropose {
  using state_type = int;
  std::size_t action_count() const { return 3; }
};

struct AgentWithoutState {
  std::size_t action_count() const { return 3; }
  int propose(int s, int a) const { return s + a; }
};

struct GoodObservation {
  std::size_t observation_size(const World& w) const { return static_cast<std::size_t>(w.cells); }
  void observe(const World&, std::size_t, std::span<float>) const {}
};

// observe() is not const: the model would change while observing.
struct ObservationNotConst {
  std::size_t observation_size(const World& w) const { return static_cast<std::size_t>(w.cells); }
  void observe(const World&, std::size_t, std::span<float>) {}
};

struct GoodStateModel : GoodObservation {
  std::size_t state_size(const World&) const { return 8; }
  void write_state(const World&, std::span<float>) const {}
};

using T = decpomdp::Transition<World>;

struct GoodTerm {
  static constexpr std::string_view name = "good";
  double operator()(const T&, std::size_t) const { return 1.0; }
};

// The reward takes the agent first: a RewardSpec's call is (transition, agent).
struct RewardWrongOrder {
  double operator()(std::size_t, const T&) const { return 1.0; }
};

// Algorithm: every part present (the hyperparameters are reflected after the namespace).
struct GoodConfig {
  std::size_t num_envs = 1;
  static constexpr std::array<decpomdp::reflect::Help, 1> help{{{"num_envs", "environments stepped together"}}};
};

struct GoodUpdate {
  double loss = 0.0;
  static constexpr std::array<decpomdp::reflect::Help, 1> help{{{"loss", "the loss"}}};
};

struct GoodAlgorithm {
  using config_type = GoodConfig;
  using update_type = GoodUpdate;
  static std::string_view name() { return "good"; }
  GoodAlgorithm(decpomdp::ppo::Spaces, GoodConfig, std::uint64_t, std::size_t) {}
  template <class Env>
  std::optional<decpomdp::IterationReportOf<GoodUpdate>> iterate(decpomdp::VectorEnv<Env>&, decpomdp::ThreadPool&,
                                                                 const std::function<bool()>&) {
    return std::nullopt;
  }
  std::uint64_t iterations() const { return 0; }
  std::uint64_t timesteps() const { return 0; }
  std::uint64_t episodes() const { return 0; }
  void write_state(decpomdp::nn::Archive&) const {}
  void read_state(const decpomdp::nn::Archive&) {}
  const decpomdp::ppo::Actors& actors() const;
};

// The most common omission: the update statistics the progress log needs.
struct AlgorithmWithoutUpdateType {
  using config_type = GoodConfig;
  static std::string_view name() { return "no-update"; }
  AlgorithmWithoutUpdateType(decpomdp::ppo::Spaces, GoodConfig, std::uint64_t, std::size_t) {}
};

// iterate() reports another update type than update_type (the progress log's columns).
struct AlgorithmWithOtherReport : GoodAlgorithm {
  using GoodAlgorithm::GoodAlgorithm;
  template <class Env>
  std::optional<decpomdp::IterationReportOf<decpomdp::ppo::UpdateStats>> iterate(decpomdp::VectorEnv<Env>&,
                                                                                 decpomdp::ThreadPool&,
                                                                                 const std::function<bool()>&) {
    return std::nullopt;
  }
};

}  // namespace models

BOOST_HANA_ADAPT_STRUCT(models::GoodConfig, num_envs);
BOOST_HANA_ADAPT_STRUCT(models::GoodUpdate, loss);
