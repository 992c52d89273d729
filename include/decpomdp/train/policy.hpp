/// @file policy.hpp
/// @brief A trained policy for deployment: loaded from a checkpoint or a policy file, it
/// maps each agent's own observation (and action mask) to its action.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/concepts.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/version.hpp"

namespace decpomdp::train {

/// @brief The actor part of a trained learner: decentralised execution, each agent acting
/// on its own observation.
///
/// @code
/// auto policy = decpomdp::train::Policy::load("runs/r1/policy.ckpt");   // or a checkpoint
/// policy.check(env);                                                   // same sizes?
/// decpomdp::Rng rng{7};
/// policy.act(observations, masks, actions, rng, /*greedy=*/true);
/// @endcode
class Policy {
 public:
  /// @brief Wraps actors.
  /// @param actors The trained actors.
  explicit Policy(ppo::Actors actors) : actors_(std::move(actors)) {}

  /// @brief Loads the policy of a checkpoint or a policy file.
  /// @param file The file.
  /// @return The policy.
  /// @throws std::runtime_error naming the file if it is unreadable, damaged or holds no policy.
  [[nodiscard]] static Policy load(const std::filesystem::path& file) {
    const nn::Archive archive = nn::Archive::read(file);
    Policy policy(ppo::Actors::load(archive));
    if (archive.contains("environment")) {
      try {
        policy.environment_ = nlohmann::json::parse(archive.text("environment"));
      } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(file.string() + ": section 'environment': " + e.what());
      }
    }
    return policy;
  }

  /// @brief Writes a policy file (the actors only) atomically.
  /// @param file The file.
  void save(const std::filesystem::path& file) const {
    nn::Archive archive(file.string());
    archive.put_text("meta", nlohmann::json{{"kind", "policy"}, {"library_version", std::string(version_string)}}.dump());
    if (!environment_.is_null()) archive.put_text("environment", environment_.dump());
    actors_.save(archive);
    archive.write(file);
  }

  /// @brief What the environment must be for this policy (observation options, masks,
  /// agents, ...), as the program that trained it described it; saved with the policy.
  /// @return The description, or null when none was recorded.
  [[nodiscard]] const nlohmann::json& environment() const noexcept { return environment_; }
  /// @brief Records what the environment must be for this policy.
  /// @param description Any JSON value (null: none).
  void set_environment(nlohmann::json description) { environment_ = std::move(description); }

  /// @brief The spaces it acts in.
  /// @return The spaces.
  [[nodiscard]] const ppo::Spaces& spaces() const noexcept { return actors_.spaces(); }
  /// @brief The actors.
  /// @return A const reference.
  [[nodiscard]] const ppo::Actors& actors() const noexcept { return actors_; }

  /// @brief The same policy acting for a team of another size (ppo::Actors::for_team()),
  /// with the same environment description; its recurrent state starts afresh.
  /// @param agents The team's size.
  /// @return The policy.
  /// @throws std::invalid_argument if its actors do not serve any team.
  [[nodiscard]] Policy for_team(std::size_t agents) const {
    Policy out(actors_.for_team(agents));
    out.environment_ = environment_;
    return out;
  }

  /// @brief Checks that an environment has the sizes the policy was trained for.
  /// @tparam E An Environment.
  /// @param env The environment.
  /// @throws std::invalid_argument describing both sizes if they differ.
  template <Environment E>
  void check(const E& env) const {
    const ppo::Spaces s = ppo::spaces_of(env);
    if (!(s == spaces())) {
      throw std::invalid_argument("policy was trained for spaces " + to_json(spaces()).dump() +
                                  ", the environment has " + to_json(s).dump());
    }
  }

  /// @brief Starts an episode: a recurrent policy forgets what it saw (no-op for a
  /// feed-forward one). Call it before the first act() of every episode.
  void begin_episode() const { ppo::Actors::begin_episode(workspace_); }

  /// @brief Chooses actions, each agent from its own observation and mask. Not safe to call
  /// from several threads at once on one object (copy the Policy per thread).
  /// @param observations `rows * observation_size` values (rows a multiple of the agent count).
  /// @param masks `rows * action_width` flags (non-zero = allowed), or empty.
  /// @param actions Receives one action per row.
  /// @param rng The generator (unused when greedy).
  /// @param greedy Most likely actions instead of samples.
  void act(std::span<const float> observations, std::span<const std::uint8_t> masks, std::span<int> actions, Rng& rng,
           bool greedy) const {
    actors_.act(observations, masks, actions, rng, greedy, workspace_);
  }

  /// @brief As act() above, returning the actions (allocates the result).
  /// @param observations `rows * observation_size` values.
  /// @param masks `rows * action_width` flags, or empty.
  /// @param rng The generator.
  /// @param greedy Most likely actions.
  /// @return One action per row.
  [[nodiscard]] std::vector<int> act(std::span<const float> observations, std::span<const std::uint8_t> masks, Rng& rng,
                                     bool greedy) const {
    std::vector<int> actions(observations.size() / spaces().observation_size);
    act(observations, masks, actions, rng, greedy);
    return actions;
  }

  /// @brief One agent's action from its own observation alone (decentralised execution on
  /// board one robot): the same action act() gives that agent's row.
  /// @param agent The agent's index.
  /// @param observation Its `observation_size` values.
  /// @param mask Its `action_width` flags (non-zero = allowed), or empty.
  /// @param rng The generator (unused when greedy).
  /// @param greedy Most likely action instead of a sample.
  /// @return The action.
  /// @throws std::invalid_argument for a bad agent index or buffer length.
  [[nodiscard]] int act_agent(std::size_t agent, std::span<const float> observation,
                              std::span<const std::uint8_t> mask, Rng& rng, bool greedy) const {
    return actors_.act_agent(agent, observation, mask, rng, greedy, workspace_);
  }

 private:
  ppo::Actors actors_;
  nlohmann::json environment_;
  mutable ppo::ActWorkspace workspace_;
};

}  // namespace decpomdp::train
