/// @file algorithm.hpp
/// @brief The Algorithm concept: what a learning algorithm provides so that train::Trainer
/// can run it (rollouts, evaluation, `progress.csv`, checkpoints with exact resume) and
/// train::Policy can deploy it. MAPPO and IPPO model it; so can an algorithm of your own
/// (examples/custom_algorithm, docs/algorithms.md).
///
/// Minimal complete definition, for an algorithm `A` on environments `Env`:
/// | part | what it is |
/// |---|---|
/// | `static std::string_view name()` | the name in `config.json`, checkpoints and policy files |
/// | `typename A::config_type` | its hyperparameters: a reflected struct (reflect.hpp) with a `num_envs` field |
/// | `A(ppo::Spaces, config_type, std::uint64_t seed, std::size_t threads)` | fresh state; throws std::invalid_argument for a bad config |
/// | `typename A::update_type` | what one update reports: a reflected struct, one `progress.csv` column per field |
/// | `std::optional<IterationReportOf<update_type>> iterate(VectorEnv<Env>&, ThreadPool&, const std::function<bool()>& stop)` | one iteration on the environments' current episodes; nothing when `stop()` turned true (the trainer restores the last checkpointed state) |
/// | `iterations()`, `timesteps()`, `episodes()` (const) | the running totals |
/// | `void write_state(nn::Archive&) const`, `void read_state(const nn::Archive&)` | everything that decides what happens next (networks, optimiser moments, generators, counters), for exact resume; read_state refuses a state of another algorithm, config or seed |
/// | `const ppo::Actors& actors() const` | the decentralised policy: each agent's action from its own observation (the greedy action is the highest output) |
///
/// Optional parts the trainer uses when present: `static VectorEnvOptions
/// vector_env_options(bool record_actions)` (default: write global states),
/// `void spread_over(distributed::Group&)` (needed for Trainer::spread_over) and
/// `void set_actors(const ppo::Actors&)` (needed for Trainer::start_from).
///
/// For a readable error when a type falls short, call `explain_algorithm<A, Env>()`.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string_view>

#include "decpomdp/concepts.hpp"
#include "decpomdp/distributed/group.hpp"
#include "decpomdp/episodes.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/reflect.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp {

/// @brief The algorithm has a name.
/// @tparam A Candidate algorithm type.
template <class A>
concept NamedAlgorithm = requires {
  { A::name() } -> std::convertible_to<std::string_view>;
};

/// @brief The algorithm is built from the environment's spaces, a reflected config with a
/// `num_envs` field, a seed and a thread count.
/// @tparam A Candidate algorithm type.
template <class A>
concept ConfiguredAlgorithm =
    requires { typename A::config_type; } && reflect::Reflected<typename A::config_type> &&
    requires(const typename A::config_type& c) {
      { c.num_envs } -> std::convertible_to<std::size_t>;
    } && std::constructible_from<A, ppo::Spaces, typename A::config_type, std::uint64_t, std::size_t>;

/// @brief The algorithm's updates report a reflected struct of statistics.
/// @tparam A Candidate algorithm type.
template <class A>
concept ReportsUpdates = requires { typename A::update_type; } && reflect::Reflected<typename A::update_type>;

/// @brief The algorithm runs one iteration on a VectorEnv of @p Env.
/// @tparam A Candidate algorithm type (a ReportsUpdates).
/// @tparam Env The environment type.
template <class A, class Env>
concept IteratesOn = ReportsUpdates<A> && requires(A& a, VectorEnv<Env>& envs, ThreadPool& pool,
                                                   const std::function<bool()>& stop) {
  { a.iterate(envs, pool, stop) } -> std::same_as<std::optional<IterationReportOf<typename A::update_type>>>;
};

/// @brief The algorithm counts iterations, joint timesteps and episodes.
/// @tparam A Candidate algorithm type.
template <class A>
concept CountsTraining = requires(const A& a) {
  { a.iterations() } -> std::convertible_to<std::uint64_t>;
  { a.timesteps() } -> std::convertible_to<std::uint64_t>;
  { a.episodes() } -> std::convertible_to<std::uint64_t>;
};

/// @brief The algorithm writes its full state into an archive and reads it back.
/// @tparam A Candidate algorithm type.
template <class A>
concept Checkpoints = requires(const A& ca, A& a, nn::Archive& out, const nn::Archive& in) {
  ca.write_state(out);
  a.read_state(in);
};

/// @brief The algorithm's policy is a set of decentralised actors (train::Policy deploys it).
/// @tparam A Candidate algorithm type.
template <class A>
concept DeploysActors = requires(const A& a) {
  { a.actors() } -> std::convertible_to<const ppo::Actors&>;
};

/// @brief A learning algorithm that train::Trainer runs on environments of type @p Env
/// (the file's table is its minimal complete definition).
/// @tparam A Candidate algorithm type.
/// @tparam Env The environment type.
template <class A, class Env>
concept Algorithm = Environment<Env> && NamedAlgorithm<A> && ConfiguredAlgorithm<A> && IteratesOn<A, Env> &&
                    CountsTraining<A> && Checkpoints<A> && DeploysActors<A>;

/// @brief The algorithm can spread its work over processes (Trainer::spread_over).
/// @tparam A Candidate algorithm type.
template <class A>
concept SpreadsOver = requires(A& a, distributed::Group& group) { a.spread_over(group); };

/// @brief The algorithm can start from given actors (Trainer::start_from).
/// @tparam A Candidate algorithm type.
template <class A>
concept StartsFromActors = requires(A& a, const ppo::Actors& actors) { a.set_actors(actors); };

/// @brief The algorithm trains teams of several sizes (Trainer::rotate_over): add_team()
/// registers one by its spaces and iterate() takes the team's index after the stop test.
/// @tparam A Candidate algorithm type.
/// @tparam Env The environment type.
template <class A, class Env>
concept TrainsTeams = requires(A& a, const ppo::Spaces& spaces, VectorEnv<Env>& envs, ThreadPool& pool,
                               const std::function<bool()>& stop, std::size_t team) {
  { a.add_team(spaces) } -> std::convertible_to<std::size_t>;
  a.iterate(envs, pool, stop, team);
};

/// @brief The VectorEnv options algorithm @p A asks for (global states written unless it
/// says otherwise).
/// @tparam A An algorithm type.
/// @param record_actions Keep action histories (for snapshots and checkpoints).
/// @return The options.
template <class A>
[[nodiscard]] VectorEnvOptions vector_env_options_for(bool record_actions) {
  if constexpr (requires { A::vector_env_options(record_actions); }) {
    return A::vector_env_options(record_actions);
  } else {
    return VectorEnvOptions{.write_states = true, .record_actions = record_actions};
  }
}

/// @brief Fails to compile, naming the first missing part, when @p A is not an Algorithm
/// on @p Env.
/// @tparam A Candidate algorithm type.
/// @tparam Env The environment type.
/// @return true when A models Algorithm<Env>.
template <class A, class Env>
consteval bool explain_algorithm() {
  if constexpr (!explain_environment<Env>()) {
    return false;
  } else if constexpr (!NamedAlgorithm<A>) {
    static_assert(NamedAlgorithm<A>, "not an Algorithm: missing `static std::string_view name()`");
  } else if constexpr (!requires { typename A::config_type; }) {
    static_assert(requires { typename A::config_type; }, "not an Algorithm: missing `using config_type = ...;`");
  } else if constexpr (!ConfiguredAlgorithm<A>) {
    static_assert(ConfiguredAlgorithm<A>,
                  "not an Algorithm: config_type must be reflected (reflect.hpp) with a `num_envs` field, and "
                  "`A(ppo::Spaces, config_type, std::uint64_t seed, std::size_t threads)` must exist");
  } else if constexpr (!ReportsUpdates<A>) {
    static_assert(ReportsUpdates<A>, "not an Algorithm: missing `using update_type = ...;` (a reflected struct)");
  } else if constexpr (!IteratesOn<A, Env>) {
    static_assert(IteratesOn<A, Env>,
                  "not an Algorithm: missing `std::optional<IterationReportOf<update_type>> iterate(VectorEnv<Env>&, "
                  "ThreadPool&, const std::function<bool()>& stop)`");
  } else if constexpr (!CountsTraining<A>) {
    static_assert(CountsTraining<A>, "not an Algorithm: missing `iterations()`, `timesteps()` or `episodes()` (const)");
  } else if constexpr (!Checkpoints<A>) {
    static_assert(Checkpoints<A>,
                  "not an Algorithm: missing `void write_state(nn::Archive&) const` or `void read_state(const "
                  "nn::Archive&)`");
  } else if constexpr (!DeploysActors<A>) {
    static_assert(DeploysActors<A>, "not an Algorithm: missing `const ppo::Actors& actors() const`");
  }
  return Algorithm<A, Env>;
}

}  // namespace decpomdp
