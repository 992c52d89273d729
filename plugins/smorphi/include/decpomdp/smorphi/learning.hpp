/// @file learning.hpp
/// @brief Learned policies in the Smorphi world: a Controller that runs a trained policy's
/// decentralised actors (each robot on its own observation and mask), the hyperparameters
/// tuned for the coverage task, and the shipped training, test and comparison maps of a size.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "decpomdp/ppo/config.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/smorphi/controller.hpp"
#include "decpomdp/train/policy.hpp"

namespace decpomdp::smorphi {

/// @brief Runs a trained policy (train::Policy) as a Smorphi Controller. Only the actors
/// are used: robot i's action depends on robot i's observation and mask row alone.
class PolicyController final : public Controller {
 public:
  /// @brief Wraps a policy.
  /// @param policy The trained policy.
  /// @param greedy Most likely actions (else sampled, seeded per episode by reset()).
  explicit PolicyController(train::Policy policy, bool greedy = true) : policy_(std::move(policy)), greedy_(greedy) {}

  /// @brief The name in reports.
  /// @return "policy" (greedy) or "policy-sampled".
  [[nodiscard]] std::string name() const override { return greedy_ ? "policy" : "policy-sampled"; }

  /// @brief Reseeds the sampling and starts the policy's episode (a recurrent one forgets).
  /// @param seed The episode's controller seed.
  void reset(std::uint64_t seed) override {
    rng_.reseed(seed);
    policy_.begin_episode();
  }

  /// @brief One action per robot from its own observation and mask. A policy that serves
  /// any team (ppo::Actors::serves_any_team(): one shared network without agent ids, on a
  /// team-invariant observation) acts for a team of any size.
  /// @param decision The observations and masks (the world state is not read).
  /// @param actions Receives the actions.
  /// @throws std::invalid_argument if the observation length differs from the policy's.
  void act(const Decision& decision, std::span<int> actions) override {
    if (actions.size() != policy_.spaces().agents && policy_.actors().serves_any_team()) {
      policy_ = policy_.for_team(actions.size());  // at an episode's first step: a world's team does not change
    }
    if (decision.observation_size != policy_.spaces().observation_size ||
        decision.action_count != policy_.spaces().action_width) {
      throw std::invalid_argument("PolicyController: the policy was trained on observations of " +
                                  std::to_string(policy_.spaces().observation_size) + " values and " +
                                  std::to_string(policy_.spaces().action_width) + " actions, the world has " +
                                  std::to_string(decision.observation_size) + " and " +
                                  std::to_string(decision.action_count) +
                                  " (the window side, the number of robots unless the policy observes --neighbours, the next-step and "
                                  "shared-shapes options and the shape set must match training)");
    }
    policy_.act(decision.observations, decision.mask, actions, rng_, greedy_);
  }

  /// @brief The policy.
  /// @return A const reference.
  [[nodiscard]] const train::Policy& policy() const noexcept { return policy_; }

 private:
  train::Policy policy_;
  bool greedy_;
  Rng rng_{0};
};

/// @brief The PPO hyperparameters tuned for the coverage task on a 2-core machine (the
/// `coverage` preset; docs/results.md tells how they were chosen): 8 workers, 4096 steps
/// per iteration in minibatches of 1024, 4 epochs, learning rate 5e-4, 64-64 networks.
/// @return The configuration.
[[nodiscard]] inline ppo::Config coverage_preset() {
  ppo::Config c;
  c.num_envs = 8;
  c.batch_size = 4096;
  c.minibatch_size = 1024;
  c.epochs = 4;
  c.actor_learning_rate = 5e-4;
  c.critic_learning_rate = 5e-4;
  c.gamma = 0.99;
  c.entropy_coef = 0.01;
  c.hidden_sizes = {64, 64};
  return c;
}

/// @brief A named preset: `coverage` or one of ppo::preset's.
/// @param name The preset's name.
/// @return The configuration.
/// @throws std::invalid_argument for an unknown name (the message lists the known ones).
[[nodiscard]] inline ppo::Config training_preset(std::string_view name) {
  if (name == "coverage") return coverage_preset();
  std::string known = "coverage";
  for (std::string_view n : ppo::preset_names()) {
    if (n == name) return ppo::preset(name);
    known += ", " + std::string(n);
  }
  throw std::invalid_argument("unknown preset '" + std::string(name) + "' (known: " + known + ")");
}

/// @brief Which shipped maps.
enum class MapSet : std::uint8_t {
  training,    ///< `train/<size>_<k>.map`, k = 1, 2, ...
  test,        ///< `test/<size>_<k>.map`: unseen during training
  comparison,  ///< `compare/<size>_<k>.map`: the fixed-morphology comparison
  validation,  ///< `validation/<size>_<k>.map`: generated, never trained on; every choice of recipe, seed or checkpoint
};

/// @brief The shipped maps of a size, in order of their number.
/// @param maps_dir The maps folder (holding train/, test/, validation/ and compare/).
/// @param set Which maps.
/// @param size The map side (13, 16, 18 or 20).
/// @return The files `<dir>/<size>_1.map`, `<size>_2.map`, ... that exist.
/// @throws std::runtime_error if there is none.
[[nodiscard]] inline std::vector<std::filesystem::path> shipped_maps(const std::filesystem::path& maps_dir, MapSet set,
                                                                     int size) {
  const char* sub = set == MapSet::training     ? "train"
                    : set == MapSet::test       ? "test"
                    : set == MapSet::validation ? "validation"
                                                : "compare";
  std::vector<std::filesystem::path> out;
  for (int k = 1;; ++k) {
    const std::filesystem::path p = maps_dir / sub / (std::to_string(size) + "_" + std::to_string(k) + ".map");
    if (!std::filesystem::exists(p)) break;
    out.push_back(p);
  }
  if (out.empty()) {
    throw std::runtime_error((maps_dir / sub).string() + ": no maps of size " + std::to_string(size) + " (" +
                             std::to_string(size) + "_1.map, ...)");
  }
  return out;
}

}  // namespace decpomdp::smorphi
