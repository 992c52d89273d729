/// @file ppo/learner_state.hpp
/// @brief What a PPO learner learns and carries from one iteration to the next, apart from
/// the operations on it (ppo.hpp) and from the buffers an iteration reuses: the networks,
/// the optimiser moments, the value normalisers, the generators, the counters and the
/// recurrent networks' training states. It is exactly what a checkpoint holds besides the
/// run's identity (algorithm, spaces, hyperparameters, seed).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/gemm.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/value_norm.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::ppo {

/// @brief The recurrent networks' training states of one team's columns (empty matrices for
/// a feed-forward network, no flags when neither network is recurrent).
struct TrainingMemory {
  nn::Matrix<float> actor;             ///< the recurrent actor's state of every training column
  nn::Matrix<float> critic;            ///< the recurrent critic's
  std::vector<std::uint8_t> starting;  ///< the columns whose next step starts an episode
};

/// @brief The learned and carried state of a PPO learner (one entry per network group in
/// each vector: one group with parameter sharing, else one per agent).
struct LearnerState {
  Actors actors;                                   ///< the policy (the deployable part)
  std::vector<nn::Mlp<float>> critics;             ///< the value networks
  std::vector<nn::AdamState<float>> actor_adam;    ///< the actors' optimiser moments
  std::vector<nn::AdamState<float>> critic_adam;   ///< the critics' optimiser moments
  std::vector<ValueNormalizer> value_norm;         ///< the critics' return statistics
  Rng sampling{0};                                 ///< draws the actions of the rollouts
  Rng shuffling{0};                                ///< orders the minibatches
  std::uint64_t iteration = 0;                     ///< iterations completed
  std::uint64_t timesteps = 0;                     ///< joint environment steps collected
  std::uint64_t episodes = 0;                      ///< training episodes finished
  TrainingMemory memory;                           ///< the recurrent networks' states of the training columns

  /// @brief A state of new actors and nothing else yet (the learner builds the rest).
  /// @param a The actors.
  explicit LearnerState(Actors a) : actors(std::move(a)) {}

  /// @brief Whether the recurrent training states are part of the state.
  /// @return True if `starting` is kept (an actor or critic is recurrent).
  [[nodiscard]] bool recurrent() const noexcept { return !memory.starting.empty(); }
};

/// @brief Writes a team's recurrent training states: the sections `prefix + "memory/actor"`,
/// `prefix + "memory/critic"` and `prefix + "memory/starting"`.
/// @param archive The archive.
/// @param prefix Prepended to the section names ("" for the learner's own team).
/// @param memory The states.
inline void save_memory(nn::Archive& archive, const std::string& prefix, const TrainingMemory& memory) {
  const auto floats = [](const nn::Matrix<float>& m) {
    return std::span<const float>(m.data(), static_cast<std::size_t>(m.size()));
  };
  archive.put<float>(prefix + "memory/actor", floats(memory.actor));
  archive.put<float>(prefix + "memory/critic", floats(memory.critic));
  archive.put<std::uint8_t>(prefix + "memory/starting", std::span<const std::uint8_t>(memory.starting));
}

/// @brief Reads what save_memory() wrote into states of the shapes they must have.
/// @param archive The archive.
/// @param prefix As given to save_memory().
/// @param memory Receives the states; its shapes are the ones expected.
/// @throws std::runtime_error naming the archive if a section is missing or has another size.
inline void load_memory(const nn::Archive& archive, const std::string& prefix, TrainingMemory& memory) {
  const auto floats = [](nn::Matrix<float>& m) {
    return std::span<float>(m.data(), static_cast<std::size_t>(m.size()));
  };
  archive.get_into<float>(prefix + "memory/actor", floats(memory.actor));
  archive.get_into<float>(prefix + "memory/critic", floats(memory.critic));
  archive.get_into<std::uint8_t>(prefix + "memory/starting", std::span<std::uint8_t>(memory.starting));
}

/// @brief Writes a learner state into an archive: the actors ("policy/..."), for each group
/// g "critic/g", "adam/actor/g", "adam/critic/g" and "value_norm/g", the generators
/// ("rng/..."), "counters" and, when recurrent, "memory/...".
/// @param archive The archive.
/// @param state The state.
inline void save(nn::Archive& archive, const LearnerState& state) {
  state.actors.save(archive);
  for (std::size_t g = 0; g < state.critics.size(); ++g) {
    const std::string id = std::to_string(g);
    nn::save(archive, "critic/" + id, state.critics[g]);
    nn::save(archive, "adam/actor/" + id, state.actor_adam[g]);
    nn::save(archive, "adam/critic/" + id, state.critic_adam[g]);
    const auto vn = state.value_norm[g].state();
    archive.put<double>("value_norm/" + id, std::span<const double>(vn));
  }
  archive.put<std::uint64_t>("rng/sampling", std::span<const std::uint64_t>(state.sampling.state()));
  archive.put<std::uint64_t>("rng/shuffling", std::span<const std::uint64_t>(state.shuffling.state()));
  archive.put<std::uint64_t>("counters", std::vector<std::uint64_t>{state.iteration, state.timesteps, state.episodes});
  if (state.recurrent()) save_memory(archive, "", state.memory);
}

/// @brief Reads a state written by save() into @p state, all or nothing: the sections must
/// have the shapes @p state has (the learner's spaces and hyperparameters decide them).
/// @param archive The archive.
/// @param state Receives the state; unchanged if anything fails.
/// @throws std::runtime_error naming the archive if a section is missing or has another
/// shape, or its actors have another sharing, agent-id input or network shape.
inline void load_into(const nn::Archive& archive, LearnerState& state) {
  LearnerState loaded = state;
  loaded.actors = Actors::load(archive);
  if (loaded.actors.share_parameters() != state.actors.share_parameters() ||
      loaded.actors.agent_id() != state.actors.agent_id()) {
    archive.fail("its policy's parameter sharing or agent-id input differs from the config");
  }
  for (std::size_t g = 0; g < state.actors.groups(); ++g) {
    if (!(loaded.actors.net(g).spec == state.actors.net(g).spec)) archive.fail("its actor network has another shape");
  }
  for (std::size_t g = 0; g < loaded.critics.size(); ++g) {
    const std::string id = std::to_string(g);
    nn::load_into(archive, "critic/" + id, loaded.critics[g]);
    nn::load_into(archive, "adam/actor/" + id, loaded.actor_adam[g]);
    nn::load_into(archive, "adam/critic/" + id, loaded.critic_adam[g]);
    std::array<double, 3> vn{};
    archive.get_into<double>("value_norm/" + id, std::span<double>(vn));
    loaded.value_norm[g].set_state(vn);
  }
  std::array<std::uint64_t, 4> sampling{}, shuffling{};
  archive.get_into<std::uint64_t>("rng/sampling", std::span<std::uint64_t>(sampling));
  archive.get_into<std::uint64_t>("rng/shuffling", std::span<std::uint64_t>(shuffling));
  loaded.sampling.set_state(sampling);
  loaded.shuffling.set_state(shuffling);
  std::array<std::uint64_t, 3> counters{};
  archive.get_into<std::uint64_t>("counters", std::span<std::uint64_t>(counters));
  loaded.iteration = counters[0];
  loaded.timesteps = counters[1];
  loaded.episodes = counters[2];
  if (loaded.recurrent()) load_memory(archive, "", loaded.memory);
  state = std::move(loaded);  // everything was read and checked
}

}  // namespace decpomdp::ppo
