/// @file imitation.hpp
/// @brief Imitation of a teacher by the decentralised actors: demonstrations (each agent's
/// own observation and mask, and the action a teacher chose for it) and behaviour cloning,
/// the cross-entropy of the actors' masked policy at the teacher's actions, minimised with
/// Adam. The teacher may know more than the agents (a planner that sees the whole state):
/// the student only ever sees what its actors see. DAgger (Ross et al., 2011) is
/// behaviour cloning on demonstrations gathered while the student itself acts; the
/// environment that gathers them supplies the teacher (see the Smorphi plugin's
/// imitation.hpp).
///
/// @code
/// decpomdp::train::Demonstrations demos(actors.spaces());
/// demos.add(agent, observation, mask, teacher_action);      // for every agent and step
/// decpomdp::train::Imitation imitation(actors);             // Adam state per network
/// decpomdp::Rng rng{7};
/// auto report = imitation.fit(actors, demos, {.epochs = 10}, rng);
/// @endcode
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::train {

/// @brief Labelled samples: per sample, the agent, its observation, its action mask and the
/// teacher's action.
class Demonstrations {
 public:
  /// @brief An empty set for actors of these spaces.
  /// @param spaces The spaces (observation size, action width, agents).
  explicit Demonstrations(ppo::Spaces spaces) : spaces_(std::move(spaces)) {}

  /// @brief Adds one sample.
  /// @param agent The agent.
  /// @param observation Its observation.
  /// @param mask Its action mask (empty: every action allowed).
  /// @param action The teacher's action; it must be allowed.
  /// @throws std::invalid_argument for a bad agent, length or action.
  void add(std::size_t agent, std::span<const float> observation, std::span<const std::uint8_t> mask, int action) {
    const std::size_t width = spaces_.action_width;
    if (agent >= spaces_.agents || observation.size() != spaces_.observation_size ||
        (!mask.empty() && mask.size() != width) || action < 0 ||
        static_cast<std::size_t>(action) >= spaces_.action_counts[agent] ||
        (!mask.empty() && mask[static_cast<std::size_t>(action)] == 0)) {
      throw std::invalid_argument("Demonstrations::add: agent " + std::to_string(agent) + ", " +
                                  std::to_string(observation.size()) + " observation values, " +
                                  std::to_string(mask.size()) + " mask flags, action " + std::to_string(action) +
                                  " (expected an agent below " + std::to_string(spaces_.agents) + ", " +
                                  std::to_string(spaces_.observation_size) + " values, " + std::to_string(width) +
                                  " flags or none, and an allowed action)");
    }
    agents_.push_back(static_cast<std::uint32_t>(agent));
    observations_.insert(observations_.end(), observation.begin(), observation.end());
    if (mask.empty()) {
      masks_.insert(masks_.end(), width, 1);
    } else {
      masks_.insert(masks_.end(), mask.begin(), mask.end());
    }
    actions_.push_back(action);
  }

  /// @brief Appends another set's samples.
  /// @param other A set of the same spaces.
  /// @throws std::invalid_argument if the spaces differ.
  void append(const Demonstrations& other) {
    if (!(other.spaces_ == spaces_)) throw std::invalid_argument("Demonstrations::append: other spaces");
    agents_.insert(agents_.end(), other.agents_.begin(), other.agents_.end());
    observations_.insert(observations_.end(), other.observations_.begin(), other.observations_.end());
    masks_.insert(masks_.end(), other.masks_.begin(), other.masks_.end());
    actions_.insert(actions_.end(), other.actions_.begin(), other.actions_.end());
  }

  /// @brief The spaces.
  /// @return A const reference.
  [[nodiscard]] const ppo::Spaces& spaces() const noexcept { return spaces_; }
  /// @brief Number of samples.
  /// @return The count.
  [[nodiscard]] std::size_t size() const noexcept { return actions_.size(); }
  /// @brief A sample's agent.
  /// @param i The sample.
  /// @return Its agent.
  [[nodiscard]] std::size_t agent(std::size_t i) const { return agents_.at(i); }
  /// @brief A sample's observation.
  /// @param i The sample.
  /// @return Its values.
  [[nodiscard]] std::span<const float> observation(std::size_t i) const {
    return std::span<const float>(observations_).subspan(i * spaces_.observation_size, spaces_.observation_size);
  }
  /// @brief A sample's mask.
  /// @param i The sample.
  /// @return Its flags.
  [[nodiscard]] std::span<const std::uint8_t> mask(std::size_t i) const {
    return std::span<const std::uint8_t>(masks_).subspan(i * spaces_.action_width, spaces_.action_width);
  }
  /// @brief A sample's teacher action.
  /// @param i The sample.
  /// @return The action.
  [[nodiscard]] int action(std::size_t i) const { return actions_.at(i); }

 private:
  ppo::Spaces spaces_;
  std::vector<std::uint32_t> agents_;
  std::vector<float> observations_;
  std::vector<std::uint8_t> masks_;
  std::vector<int> actions_;
};

/// @brief Settings of behaviour cloning.
struct ImitationConfig {
  std::size_t epochs = 10;           ///< passes over the demonstrations
  std::size_t minibatch_size = 512;  ///< samples per gradient step
  double learning_rate = 1e-3;       ///< Adam step size
  double max_grad_norm = 10.0;       ///< global-norm gradient clip (0 disables)
};

/// @brief What one fit() did.
struct ImitationReport {
  std::size_t samples = 0;         ///< demonstrations fitted
  std::size_t gradient_steps = 0;  ///< Adam steps taken
  double loss = 0.0;               ///< mean cross-entropy over the last epoch
  double accuracy = 0.0;           ///< share of the last epoch's samples whose most likely action was the teacher's
};

/// @brief Behaviour cloning of the actors, with one Adam state per network kept across
/// calls (so DAgger rounds continue one optimisation).
class Imitation {
 public:
  /// @brief Zero Adam moments for each of the actors' networks.
  /// @param actors The actors to train.
  explicit Imitation(const ppo::Actors& actors) {
    for (std::size_t g = 0; g < actors.groups(); ++g) adam_.emplace_back(actors.net(g).parameters.size());
  }

  /// @brief Minimises the mean cross-entropy `-log pi(teacher action | observation)` of the
  /// masked policy over the demonstrations: `config.epochs` passes in a fresh random order,
  /// each group's samples in minibatches. Deterministic for a given @p rng state.
  /// @param actors The actors (updated).
  /// @param demos The demonstrations (their spaces must be the actors').
  /// @param config The settings.
  /// @param rng Shuffles the samples.
  /// @return The last epoch's loss and accuracy.
  /// @throws std::invalid_argument if the spaces differ, a setting is zero or the actors
  /// are not the ones this object was made for.
  ImitationReport fit(ppo::Actors& actors, const Demonstrations& demos, const ImitationConfig& config, Rng& rng) {
    if (!(demos.spaces() == actors.spaces())) {
      throw std::invalid_argument("Imitation::fit: the demonstrations have spaces " + to_json(demos.spaces()).dump() +
                                  ", the actors " + to_json(actors.spaces()).dump());
    }
    if (config.epochs == 0 || config.minibatch_size == 0 || !(config.learning_rate > 0)) {
      throw std::invalid_argument("Imitation::fit: epochs, minibatch_size and learning_rate must be positive");
    }
    if (adam_.size() != actors.groups()) throw std::invalid_argument("Imitation::fit: actors of another shape");
    const std::size_t width = actors.spaces().action_width;
    const nn::AdamConfig adam{config.learning_rate, 0.9, 0.999, 1e-5};
    ImitationReport report;
    report.samples = demos.size();
    for (std::size_t g = 0; g < actors.groups(); ++g) {
      std::vector<std::size_t> order;
      for (std::size_t i = 0; i < demos.size(); ++i) {
        if (actors.group_of(demos.agent(i)) == g) order.push_back(i);
      }
      if (order.empty()) continue;
      nn::Mlp<float>& net = actors.net(g);
      const std::size_t m_max = std::min(config.minibatch_size, order.size());
      inputs_.resize(static_cast<Eigen::Index>(actors.input_size()), static_cast<Eigen::Index>(m_max));
      if (workspace_.capacity < static_cast<Eigen::Index>(m_max) || workspace_.outputs.size() != net.spec.layer_count()) {
        workspace_.resize(net.spec, m_max);
      }
      log_probs_.resize(width);
      nn::Vector<float> grad(net.parameters.size());
      for (std::size_t epoch = 0; epoch < config.epochs; ++epoch) {
        rng.shuffle(std::span<std::size_t>(order));
        const bool last = epoch + 1 == config.epochs;
        for (std::size_t start = 0; start < order.size(); start += m_max) {
          const std::size_t m = std::min(m_max, order.size() - start);
          for (std::size_t j = 0; j < m; ++j) {
            const std::size_t i = order[start + j];
            actors.write_input(demos.observation(i), demos.agent(i), inputs_.col(static_cast<Eigen::Index>(j)).data());
          }
          const auto logits = nn::forward(net, inputs_.leftCols(static_cast<Eigen::Index>(m)), workspace_);
          auto dlogits = nn::output_gradient(workspace_);
          const float weight = -1.0f / static_cast<float>(m);
          for (std::size_t j = 0; j < m; ++j) {
            const std::size_t i = order[start + j];
            const auto col = static_cast<Eigen::Index>(j);
            const std::span<const float> z(logits.col(col).data(), width);
            nn::masked_log_softmax<float>(z, demos.mask(i), log_probs_);
            const int action = demos.action(i);
            if (last) {
              report.loss -= log_probs_[static_cast<std::size_t>(action)];
              report.accuracy += nn::greedy<float>(z, demos.mask(i)) == action ? 1.0 : 0.0;
            }
            nn::log_prob_entropy_gradient<float>(log_probs_, demos.mask(i), action, weight, 0.0f,
                                                 std::span<float>(dlogits.col(col).data(), width));
          }
          grad.setZero();
          nn::backward(net, inputs_.leftCols(static_cast<Eigen::Index>(m)), workspace_, grad);
          nn::clip_by_global_norm(grad, config.max_grad_norm);
          nn::adam_step(adam, adam_[g], net.parameters, grad);
          ++report.gradient_steps;
        }
      }
    }
    if (report.samples > 0) {
      report.loss /= static_cast<double>(report.samples);
      report.accuracy /= static_cast<double>(report.samples);
    }
    return report;
  }

 private:
  std::vector<nn::AdamState<float>> adam_;
  nn::Matrix<float> inputs_;
  nn::MlpWorkspace<float> workspace_;
  std::vector<float> log_probs_;
};

}  // namespace decpomdp::train
