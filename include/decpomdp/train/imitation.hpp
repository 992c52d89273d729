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
/// A recurrent student learns from whole episodes: the demonstrations then keep every step
/// of every agent in order (steps without a usable label as unlabelled samples) with the
/// episode starts, and fit() trains on sequences of them (see fit()).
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

/// @brief Samples in the order they were seen: per sample, the agent, its observation, its
/// action mask, the teacher's action (or none: unlabelled) and whether it is the agent's
/// first step of an episode.
class Demonstrations {
 public:
  /// @brief An empty set for actors of these spaces.
  /// @param spaces The spaces (observation size, action width, agents).
  explicit Demonstrations(ppo::Spaces spaces) : spaces_(std::move(spaces)), pending_start_(spaces_.agents, 1) {}

  /// @brief Marks the next sample of every agent as the first step of an episode (the first
  /// samples of a fresh set are marked so too).
  void start_episode() { std::fill(pending_start_.begin(), pending_start_.end(), std::uint8_t{1}); }

  /// @brief Adds one step without a label: a recurrent student sees it, no loss is taken.
  /// @param agent The agent.
  /// @param observation Its observation.
  /// @param mask Its action mask (empty: every action allowed).
  /// @throws std::invalid_argument for a bad agent or length.
  void add_unlabelled(std::size_t agent, std::span<const float> observation, std::span<const std::uint8_t> mask) {
    push(agent, observation, mask, -1);
  }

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
    push(agent, observation, mask, action);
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
    starts_.insert(starts_.end(), other.starts_.begin(), other.starts_.end());
    labelled_ += other.labelled_;
    start_episode();  // the other set's last episode ends here
  }

  /// @brief The spaces.
  /// @return A const reference.
  [[nodiscard]] const ppo::Spaces& spaces() const noexcept { return spaces_; }
  /// @brief Number of samples.
  /// @return The count.
  [[nodiscard]] std::size_t size() const noexcept { return actions_.size(); }
  /// @brief Number of labelled samples.
  /// @return The count.
  [[nodiscard]] std::size_t labelled() const noexcept { return labelled_; }
  /// @brief Whether a sample is its agent's first step of an episode.
  /// @param i The sample.
  /// @return true at an episode start.
  [[nodiscard]] bool starts_episode(std::size_t i) const { return starts_.at(i) != 0; }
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
  /// @return The action, or -1 for an unlabelled sample.
  [[nodiscard]] int action(std::size_t i) const { return actions_.at(i); }

 private:
  void push(std::size_t agent, std::span<const float> observation, std::span<const std::uint8_t> mask, int action) {
    if (agent >= spaces_.agents || observation.size() != spaces_.observation_size ||
        (!mask.empty() && mask.size() != spaces_.action_width)) {
      throw std::invalid_argument("Demonstrations: agent " + std::to_string(agent) + " with " +
                                  std::to_string(observation.size()) + " observation values and " +
                                  std::to_string(mask.size()) + " mask flags");
    }
    agents_.push_back(static_cast<std::uint32_t>(agent));
    observations_.insert(observations_.end(), observation.begin(), observation.end());
    if (mask.empty()) {
      masks_.insert(masks_.end(), spaces_.action_width, 1);
    } else {
      masks_.insert(masks_.end(), mask.begin(), mask.end());
    }
    actions_.push_back(action);
    starts_.push_back(pending_start_[agent]);
    pending_start_[agent] = 0;
    if (action >= 0) ++labelled_;
  }

  ppo::Spaces spaces_;
  std::vector<std::uint32_t> agents_;
  std::vector<float> observations_;
  std::vector<std::uint8_t> masks_;
  std::vector<int> actions_;
  std::vector<std::uint8_t> starts_;
  std::vector<std::uint8_t> pending_start_;
  std::size_t labelled_ = 0;
};

/// @brief Settings of behaviour cloning.
struct ImitationConfig {
  std::size_t epochs = 10;           ///< passes over the demonstrations
  std::size_t minibatch_size = 512;  ///< samples per gradient step
  double learning_rate = 1e-3;       ///< Adam step size
  double max_grad_norm = 10.0;       ///< global-norm gradient clip (0 disables)
  std::size_t sequence_length = 16;  ///< recurrent actors: steps per training sequence
  /// Labelled samples one epoch passes over, drawn afresh at random for every epoch (whole
  /// episodes for recurrent actors); 0 or more than there are: all of them. Bounds the cost
  /// of a fit however many demonstrations have been gathered (DAgger's later rounds).
  std::size_t epoch_samples = 0;
  /// Weight of a sample's cross-entropy by its teacher action (index = action): a rare
  /// action that matters, such as a reconfiguration, can count more. Empty: every action 1;
  /// else one weight per action, none negative.
  std::vector<double> label_weights{};
};

/// @brief What one fit() did.
struct ImitationReport {
  std::size_t samples = 0;         ///< labelled demonstrations there were to fit
  std::size_t last_epoch = 0;      ///< labelled samples the last epoch passed over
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
  /// masked policy over the labelled demonstrations, each weighted by its teacher action's
  /// `config.label_weights` (if any): `config.epochs` passes in a fresh random
  /// order, each group's samples in minibatches (with `config.epoch_samples`, each pass over
  /// that share of every group's samples, a fresh random draw). Deterministic for a given
  /// @p rng state.
  ///
  /// Recurrent actors learn `-log pi(teacher action | the agent's episode so far)`: each
  /// agent's episode is cut into sequences of `config.sequence_length` steps, and at the
  /// start of every epoch the current network runs over every episode to give each sequence
  /// the state entering it. Minibatches are shuffled sets of whole sequences
  /// (`minibatch_size / sequence_length` of them); gradients flow back through time to the
  /// sequence's first step, and unlabelled steps carry the state but add no loss. With
  /// `config.epoch_samples`, each epoch draws whole episodes at random until it holds that
  /// share of the group's labelled steps, and refreshes only their states.
  /// @param actors The actors (updated).
  /// @param demos The demonstrations (their spaces must be the actors').
  /// @param config The settings.
  /// @param rng Shuffles the samples.
  /// @return The last epoch's loss and accuracy.
  /// @throws std::invalid_argument if the spaces differ, a setting is zero, the label
  /// weights are not one per action or one is negative, or the actors are not the ones this
  /// object was made for.
  ImitationReport fit(ppo::Actors& actors, const Demonstrations& demos, const ImitationConfig& config, Rng& rng) {
    if (!(demos.spaces() == actors.spaces())) {
      throw std::invalid_argument("Imitation::fit: the demonstrations have spaces " + to_json(demos.spaces()).dump() +
                                  ", the actors " + to_json(actors.spaces()).dump());
    }
    if (config.epochs == 0 || config.minibatch_size == 0 || !(config.learning_rate > 0)) {
      throw std::invalid_argument("Imitation::fit: epochs, minibatch_size and learning_rate must be positive");
    }
    if (adam_.size() != actors.groups()) throw std::invalid_argument("Imitation::fit: actors of another shape");
    check_label_weights(config.label_weights, actors.spaces().action_width);
    if (actors.recurrent() > 0) {
      if (config.sequence_length == 0 || config.sequence_length > config.minibatch_size) {
        throw std::invalid_argument("Imitation::fit: sequence_length must be positive and at most minibatch_size");
      }
      return fit_sequences(actors, demos, config, rng);
    }
    const std::size_t width = actors.spaces().action_width;
    const nn::AdamConfig adam{config.learning_rate, 0.9, 0.999, 1e-5};
    ImitationReport report;
    report.samples = demos.labelled();
    for (std::size_t g = 0; g < actors.groups(); ++g) {
      std::vector<std::size_t> order;
      for (std::size_t i = 0; i < demos.size(); ++i) {
        if (actors.group_of(demos.agent(i)) == g && demos.action(i) >= 0) order.push_back(i);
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
      const std::size_t drawn = share_of(order.size(), demos.labelled(), config.epoch_samples);
      for (std::size_t epoch = 0; epoch < config.epochs; ++epoch) {
        rng.shuffle(std::span<std::size_t>(order));
        const bool last = epoch + 1 == config.epochs;
        for (std::size_t start = 0; start < drawn; start += m_max) {
          const std::size_t m = std::min(m_max, drawn - start);
          for (std::size_t j = 0; j < m; ++j) {
            const std::size_t i = order[start + j];
            actors.write_input(demos.observation(i), demos.agent(i), inputs_.col(static_cast<Eigen::Index>(j)).data());
          }
          const auto logits = nn::forward(net, inputs_.leftCols(static_cast<Eigen::Index>(m)), workspace_);
          auto dlogits = nn::output_gradient(workspace_);
          const float weight = -1.0f / static_cast<float>(m);
          for (std::size_t j = 0; j < m; ++j) {
            const auto col = static_cast<Eigen::Index>(j);
            learn_label(demos, order[start + j], logits.col(col), dlogits.col(col), weight, config.label_weights, last,
                        report);
          }
          learning_step(g, inputs_.leftCols(static_cast<Eigen::Index>(m)), net, adam, config, grad, report);
        }
      }
    }
    return finished(report);
  }

 private:
  // Refuses label weights that are not one per action or not all at least 0.
  static void check_label_weights(const std::vector<double>& weights, std::size_t actions) {
    if (weights.empty()) return;
    if (weights.size() != actions) {
      throw std::invalid_argument("Imitation::fit: label_weights holds " + std::to_string(weights.size()) +
                                  " weights for " + std::to_string(actions) + " actions");
    }
    for (std::size_t a = 0; a < actions; ++a) {
      if (!(weights[a] >= 0)) {
        throw std::invalid_argument("Imitation::fit: label_weights[" + std::to_string(a) + "] is negative or NaN");
      }
    }
  }

  // Sample i's cross-entropy gradient (times weight and its label's weight) into dlogits;
  // the last epoch also counts its (unweighted) loss and whether the greedy action is the
  // teacher's.
  template <class Logits, class Gradient>
  void learn_label(const Demonstrations& demos, std::size_t i, const Logits& logits, Gradient dlogits, float weight,
                   const std::vector<double>& label_weights, bool last, ImitationReport& report) {
    const std::size_t width = demos.spaces().action_width;
    const std::span<const float> z(logits.data(), width);
    nn::masked_log_softmax<float>(z, demos.mask(i), log_probs_);
    const int action = demos.action(i);
    if (last) {
      ++report.last_epoch;
      report.loss -= log_probs_[static_cast<std::size_t>(action)];
      report.accuracy += nn::greedy<float>(z, demos.mask(i)) == action ? 1.0 : 0.0;
    }
    if (!label_weights.empty()) weight *= static_cast<float>(label_weights[static_cast<std::size_t>(action)]);
    nn::log_prob_entropy_gradient<float>(log_probs_, demos.mask(i), action, weight, 0.0f,
                                         std::span<float>(dlogits.data(), width));
  }

  // Backpropagates the last forward pass of group g's network, clips and takes an Adam step.
  void learning_step(std::size_t g, const Eigen::Ref<const nn::Matrix<float>>& inputs, nn::Mlp<float>& net,
                     const nn::AdamConfig& adam, const ImitationConfig& config, nn::Vector<float>& grad,
                     ImitationReport& report) {
    grad.setZero();
    nn::backward(net, inputs, workspace_, grad);
    nn::clip_by_global_norm(grad, config.max_grad_norm);
    nn::adam_step(adam, adam_[g], net.parameters, grad);
    ++report.gradient_steps;
  }

  // The report with the last epoch's sums turned into means.
  static ImitationReport finished(ImitationReport report) {
    if (report.last_epoch > 0) {
      report.loss /= static_cast<double>(report.last_epoch);
      report.accuracy /= static_cast<double>(report.last_epoch);
    }
    return report;
  }

  // How many of a group's `count` labelled samples an epoch passes over: the group's share
  // of `wanted` out of all `labelled` (rounded up), or all of them.
  static std::size_t share_of(std::size_t count, std::size_t labelled, std::size_t wanted) {
    if (wanted == 0 || wanted >= labelled) return count;
    return std::min(count, (count * wanted + labelled - 1) / labelled);
  }

  // Steps [first, first + length) of one agent's episode (indices into its samples).
  struct Sequence {
    std::size_t episode = 0;
    std::size_t first = 0;
    std::size_t length = 0;
  };

  // The samples of every episode of group g's agents, in order.
  static std::vector<std::vector<std::size_t>> episodes_of(const ppo::Actors& actors, const Demonstrations& demos,
                                                           std::size_t g) {
    std::vector<std::vector<std::size_t>> episodes;
    std::vector<std::size_t> current(actors.spaces().agents, SIZE_MAX);
    for (std::size_t i = 0; i < demos.size(); ++i) {
      const std::size_t a = demos.agent(i);
      if (actors.group_of(a) != g) continue;
      if (demos.starts_episode(i) || current[a] == SIZE_MAX) {
        current[a] = episodes.size();
        episodes.emplace_back();
      }
      episodes[current[a]].push_back(i);
    }
    return episodes;
  }

  // Writes the inputs of a batch of sequences, time-major (column t * B + s); a sequence
  // shorter than L repeats its last step (after it, so nothing before changes).
  void write_sequences(const ppo::Actors& actors, const Demonstrations& demos,
                       const std::vector<std::vector<std::size_t>>& episodes, std::span<const Sequence> batch,
                       std::size_t L) {
    const std::size_t B = batch.size();
    for (std::size_t s = 0; s < B; ++s) {
      const Sequence& q = batch[s];
      for (std::size_t t = 0; t < L; ++t) {
        const std::size_t i = episodes[q.episode][q.first + std::min(t, q.length - 1)];
        const std::size_t col = t * B + s;
        actors.write_input(demos.observation(i), demos.agent(i), inputs_.col(static_cast<Eigen::Index>(col)).data());
        starts_[col] = static_cast<std::uint8_t>(t == 0 && q.first == 0);
      }
    }
  }

  ImitationReport fit_sequences(ppo::Actors& actors, const Demonstrations& demos, const ImitationConfig& config,
                                Rng& rng) {
    const std::size_t width = actors.spaces().action_width, L = config.sequence_length;
    const auto H = static_cast<Eigen::Index>(actors.recurrent());
    const nn::AdamConfig adam{config.learning_rate, 0.9, 0.999, 1e-5};
    const std::size_t per_batch = config.minibatch_size / L;
    ImitationReport report;
    report.samples = demos.labelled();
    for (std::size_t g = 0; g < actors.groups(); ++g) {
      const std::vector<std::vector<std::size_t>> all_episodes = episodes_of(actors, demos, g);
      std::vector<std::size_t> labelled_in(all_episodes.size(), 0);
      for (std::size_t e = 0; e < all_episodes.size(); ++e) {
        for (const std::size_t i : all_episodes[e]) labelled_in[e] += demos.action(i) >= 0;
      }
      const std::size_t group_labelled = std::accumulate(labelled_in.begin(), labelled_in.end(), std::size_t{0});
      const std::size_t drawn = share_of(group_labelled, demos.labelled(), config.epoch_samples);
      std::vector<std::size_t> episode_order(all_episodes.size());
      std::iota(episode_order.begin(), episode_order.end(), std::size_t{0});
      nn::Mlp<float>& net = actors.net(g);
      const std::size_t columns = per_batch * L;
      inputs_.resize(static_cast<Eigen::Index>(actors.input_size()), static_cast<Eigen::Index>(columns));
      starts_.assign(columns, 0);
      entering_.resize(H, static_cast<Eigen::Index>(per_batch));
      if (workspace_.capacity < static_cast<Eigen::Index>(columns) || workspace_.outputs.size() != net.spec.layer_count() ||
          workspace_.gru.capacity < static_cast<Eigen::Index>(columns)) {
        workspace_.resize(net.spec, columns);
      }
      log_probs_.resize(width);
      nn::Vector<float> grad(net.parameters.size());
      std::vector<std::vector<std::size_t>> episodes;
      std::vector<Sequence> sequences;
      std::vector<std::size_t> order;
      for (std::size_t epoch = 0; epoch < config.epochs; ++epoch) {
        // This epoch's episodes: all of them, or (with epoch_samples) a fresh random draw.
        const bool draw = drawn < group_labelled;
        if (draw || epoch == 0) {
          if (draw) rng.shuffle(std::span<std::size_t>(episode_order));
          episodes.clear();
          for (std::size_t k = 0, held = 0; k < episode_order.size() && (!draw || held < drawn); ++k) {
            episodes.push_back(all_episodes[episode_order[k]]);
            held += labelled_in[episode_order[k]];
          }
          sequences.clear();
          for (std::size_t e = 0; e < episodes.size(); ++e) {
            for (std::size_t first = 0; first < episodes[e].size(); first += L) {
              sequences.push_back({e, first, std::min(L, episodes[e].size() - first)});
            }
          }
          states_.resize(H, static_cast<Eigen::Index>(sequences.size()));
          order.resize(sequences.size());
        }
        if (sequences.empty()) break;
        refresh_states(actors, demos, episodes, sequences, net, L, per_batch);
        std::iota(order.begin(), order.end(), std::size_t{0});
        rng.shuffle(std::span<std::size_t>(order));
        const bool last = epoch + 1 == config.epochs;
        std::vector<Sequence> batch;
        for (std::size_t start = 0; start < order.size(); start += per_batch) {
          const std::size_t B = std::min(per_batch, order.size() - start);
          batch.clear();
          for (std::size_t s = 0; s < B; ++s) {
            batch.push_back(sequences[order[start + s]]);
            entering_.col(static_cast<Eigen::Index>(s)) = states_.col(static_cast<Eigen::Index>(order[start + s]));
          }
          write_sequences(actors, demos, episodes, batch, L);
          const auto n = static_cast<Eigen::Index>(B * L);
          const auto logits = nn::forward(net, inputs_.leftCols(n), workspace_, entering_.leftCols(static_cast<Eigen::Index>(B)),
                                          std::span<const std::uint8_t>(starts_).first(B * L));
          auto dlogits = nn::output_gradient(workspace_);
          dlogits.setZero();
          std::size_t labelled = 0;
          for (const Sequence& q : batch) {
            for (std::size_t t = 0; t < q.length; ++t) labelled += demos.action(episodes[q.episode][q.first + t]) >= 0;
          }
          if (labelled == 0) continue;
          const float weight = -1.0f / static_cast<float>(labelled);
          for (std::size_t s = 0; s < B; ++s) {
            for (std::size_t t = 0; t < batch[s].length; ++t) {
              const std::size_t i = episodes[batch[s].episode][batch[s].first + t];
              const int action = demos.action(i);
              if (action < 0) continue;
              const auto col = static_cast<Eigen::Index>(t * B + s);
              learn_label(demos, i, logits.col(col), dlogits.col(col), weight, config.label_weights, last, report);
            }
          }
          learning_step(g, inputs_.leftCols(n), net, adam, config, grad, report);
        }
      }
    }
    return finished(report);
  }

  // The state entering each sequence under the current network: every episode from a zero
  // state, its sequences in turn, up to per_batch episodes side by side.
  void refresh_states(const ppo::Actors& actors, const Demonstrations& demos,
                      const std::vector<std::vector<std::size_t>>& episodes, const std::vector<Sequence>& sequences,
                      const nn::Mlp<float>& net, std::size_t L, std::size_t per_batch) {
    // sequences lists each episode's sequences in order, episode after episode.
    std::vector<std::size_t> first_sequence(episodes.size(), 0);
    for (std::size_t k = sequences.size(); k-- > 0;) first_sequence[sequences[k].episode] = k;
    std::vector<Sequence> batch;
    std::vector<std::size_t> ids;
    for (std::size_t e0 = 0; e0 < episodes.size(); e0 += per_batch) {
      const std::size_t e1 = std::min(episodes.size(), e0 + per_batch);
      for (std::size_t e = e0; e < e1; ++e) states_.col(static_cast<Eigen::Index>(first_sequence[e])).setZero();
      for (std::size_t k = 0;; ++k) {  // the k-th sequence of every episode of the block
        batch.clear();
        ids.clear();
        for (std::size_t e = e0; e < e1; ++e) {
          const std::size_t id = first_sequence[e] + k;
          if (id + 1 < sequences.size() && sequences[id + 1].episode == e) {  // a later sequence needs its state
            batch.push_back(sequences[id]);
            ids.push_back(id);
          }
        }
        if (batch.empty()) break;
        const std::size_t B = batch.size();
        for (std::size_t s = 0; s < B; ++s) entering_.col(static_cast<Eigen::Index>(s)) = states_.col(static_cast<Eigen::Index>(ids[s]));
        write_sequences(actors, demos, episodes, batch, L);
        nn::forward(net, inputs_.leftCols(static_cast<Eigen::Index>(B * L)), workspace_,
                    entering_.leftCols(static_cast<Eigen::Index>(B)), std::span<const std::uint8_t>(starts_).first(B * L));
        // Not the episode's last sequence, so all L steps are real: the state after step L - 1.
        for (std::size_t s = 0; s < B; ++s) {
          states_.col(static_cast<Eigen::Index>(ids[s] + 1)) =
              workspace_.gru.outputs.col(static_cast<Eigen::Index>((L - 1) * B + s));
        }
      }
    }
  }

  std::vector<nn::AdamState<float>> adam_;
  nn::Matrix<float> inputs_;
  nn::MlpWorkspace<float> workspace_;
  std::vector<float> log_probs_;
  std::vector<std::uint8_t> starts_;
  nn::Matrix<float> entering_;
  nn::Matrix<float> states_;
};

}  // namespace decpomdp::train
