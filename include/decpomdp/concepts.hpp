/// @file concepts.hpp
/// @brief Four of the five extension points of the library: Agent, ObservationModel,
/// RewardSpec and Environment, each built from small named concepts (the fifth, Algorithm,
/// is in algorithm.hpp).
///
/// Each concept's documentation lists what a model must provide (its minimal complete
/// definition). For a readable error when a type falls short, call the matching
/// `explain_*<T>()`: it reports the first missing part by name with `static_assert`.
#pragma once

#include <algorithm>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>

#include "decpomdp/random.hpp"
#include "decpomdp/types.hpp"

namespace decpomdp {

// ---------------------------------------------------------------------------- Agent

/// @brief The agent has a type for its own state (a position, a pose, a shape).
/// @tparam A Candidate agent type.
template <class A>
concept HasAgentState = requires { typename A::state_type; };

/// @brief The agent says how many actions it has.
/// @tparam A Candidate agent type.
template <class A>
concept HasActionCount = requires(const A& a) {
  { a.action_count() } -> std::convertible_to<std::size_t>;
};

/// @brief The agent proposes what an action would do from a state, before the world
/// decides whether the proposal is accepted.
/// @tparam A Candidate agent type.
template <class A>
concept ProposesActions = HasAgentState<A> && requires(const A& a, const typename A::state_type& s,
                                                      int action) { a.propose(s, action); };

/// @brief What one agent can do.
///
/// Minimal complete definition:
/// - `typename A::state_type`: the agent's own part of the world state;
/// - `std::size_t action_count() const`;
/// - `P propose(const state_type&, int action) const`: the intended outcome of an action
///   (any type P; the world resolves conflicts between proposals).
///
/// Optional: `void action_mask(const state_type&, std::span<std::uint8_t>) const` (see
/// MaskedAgent), for actions the agent itself never allows.
///
/// @code
/// struct Walker {
///   using state_type = int;                      // a cell on a line
///   std::size_t action_count() const { return 3; }
///   int propose(int cell, int action) const { return cell + action - 1; }
/// };
/// static_assert(decpomdp::Agent<Walker>);
/// @endcode
/// @tparam A Candidate agent type.
template <class A>
concept Agent = HasAgentState<A> && HasActionCount<A> && ProposesActions<A>;

/// @brief An Agent that can also forbid some of its actions in a state.
/// @tparam A Candidate agent type.
template <class A>
concept MaskedAgent = Agent<A> && requires(const A& a, const typename A::state_type& s,
                                           std::span<std::uint8_t> mask) { a.action_mask(s, mask); };

/// @brief What an agent's `propose` returns.
/// @tparam A An Agent.
template <Agent A>
using proposal_t = decltype(std::declval<const A&>().propose(
    std::declval<const typename A::state_type&>(), 0));

// ---------------------------------------------------------------------------- ObservationModel

/// @brief The model says how long one agent's observation vector is in a world.
/// @tparam M Candidate model type.
/// @tparam W World (state) type it observes.
template <class M, class W>
concept HasObservationSize = requires(const M& m, const W& world) {
  { m.observation_size(world) } -> std::convertible_to<std::size_t>;
};

/// @brief The model writes one agent's observation into a caller-owned buffer.
/// @tparam M Candidate model type.
/// @tparam W World (state) type it observes.
template <class M, class W>
concept WritesObservation = requires(const M& m, const W& world, std::size_t agent,
                                     std::span<float> out) { m.observe(world, agent, out); };

/// @brief How an agent perceives the world.
///
/// Minimal complete definition:
/// - `std::size_t observation_size(const W&) const`;
/// - `void observe(const W&, std::size_t agent, std::span<float> out) const`, which fills
///   all `observation_size` entries of @p out (the caller owns the memory, so a step
///   allocates nothing).
///
/// Optional: StateModel (a global state for centralised critics), and
/// `void reset(const W&)` / `void update(const W&)` for models with memory (such as a
/// reconstructed map), called after the world's reset and after each step, and
/// `void action_mask(const W&, std::size_t agent, std::span<std::uint8_t>) const`, a mask
/// built from what the agent knows (decpomdp::Composed applies it).
///
/// @code
/// struct SeesOwnCell {
///   std::size_t observation_size(const Line& w) const { return w.length; }
///   void observe(const Line& w, std::size_t agent, std::span<float> out) const {
///     std::ranges::fill(out, 0.0f);
///     out[w.cells[agent]] = 1.0f;
///   }
/// };
/// static_assert(decpomdp::ObservationModel<SeesOwnCell, Line>);
/// @endcode
/// @tparam M Candidate model type.
/// @tparam W World (state) type it observes.
template <class M, class W>
concept ObservationModel = HasObservationSize<M, W> && WritesObservation<M, W>;

/// @brief A model that also writes the global state for a centralised critic.
///
/// Minimal complete definition: `std::size_t state_size(const W&) const` and
/// `void write_state(const W&, std::span<float> out) const`.
/// @tparam M Candidate model type.
/// @tparam W World (state) type.
template <class M, class W>
concept StateModel = requires(const M& m, const W& world, std::span<float> out) {
  { m.state_size(world) } -> std::convertible_to<std::size_t>;
  m.write_state(world, out);
};

// ---------------------------------------------------------------------------- RewardSpec

/// @brief Per-agent rewards of one transition.
///
/// Minimal complete definition: `double operator()(const T& transition, std::size_t agent) const`
/// where T describes the transition (state before, joint action, state after, events; see
/// decpomdp::Transition). `reward::sum(...)` in reward.hpp builds RewardSpecs from terms.
///
/// @code
/// struct TeamMeets {
///   double operator()(const decpomdp::Transition<Line>& t, std::size_t) const {
///     return t.after.all_together() ? 10.0 : -0.1;
///   }
/// };
/// static_assert(decpomdp::RewardSpec<TeamMeets, decpomdp::Transition<Line>>);
/// @endcode
/// @tparam R Candidate reward type.
/// @tparam T Transition type.
template <class R, class T>
concept RewardSpec = requires(const R& r, const T& transition, std::size_t agent) {
  { r(transition, agent) } -> std::convertible_to<double>;
};

// ---------------------------------------------------------------------------- Environment

/// @brief The environment says how many agents act in it.
/// @tparam E Candidate environment type.
template <class E>
concept HasAgentCount = requires(const E& e) {
  { e.num_agents() } -> std::convertible_to<std::size_t>;
};

/// @brief The environment gives the sizes of its observation, state and action spaces.
/// @tparam E Candidate environment type.
template <class E>
concept HasSpaces = requires(const E& e, std::size_t agent) {
  { e.observation_size() } -> std::convertible_to<std::size_t>;
  { e.state_size() } -> std::convertible_to<std::size_t>;
  { e.action_count(agent) } -> std::convertible_to<std::size_t>;
};

/// @brief The environment starts an episode from a seed and writes the first observations.
/// @tparam E Candidate environment type.
template <class E>
concept Resettable = requires(E& e, std::uint64_t seed, std::span<float> observations) {
  e.reset(seed, observations);
};

/// @brief The environment steps all agents at once (a parallel, simultaneous step).
/// @tparam E Candidate environment type.
template <class E>
concept Steppable = requires(E& e, std::span<const int> joint_action, std::span<float> observations,
                             std::span<float> rewards) {
  { e.step(joint_action, observations, rewards) } -> std::same_as<StepOutcome>;
};

/// @brief The environment writes its global state (for centralised critics).
/// @tparam E Candidate environment type.
template <class E>
concept HasGlobalState = requires(const E& e, std::span<float> state) { e.state(state); };

/// @brief A Dec-POMDP that can be sampled, with a PettingZoo-style parallel interface over
/// caller-owned buffers.
///
/// Minimal complete definition:
/// - `std::size_t num_agents() const`;
/// - `std::size_t observation_size() const` (per agent), `std::size_t state_size() const`,
///   `std::size_t action_count(std::size_t agent) const`;
/// - `void reset(std::uint64_t seed, std::span<float> observations)`: starts an episode;
///   the same seed gives the same episode;
/// - `StepOutcome step(std::span<const int> joint_action, std::span<float> observations,
///   std::span<float> rewards)`: one simultaneous step;
/// - `void state(std::span<float> out) const`: the global state.
///
/// Observations are agent-major: agent i's vector is
/// `observations.subspan(i * observation_size(), observation_size())`; rewards hold one
/// entry per agent. Optional: MaskedEnvironment, ReportsMetrics.
/// @tparam E Candidate environment type.
template <class E>
concept Environment = HasAgentCount<E> && HasSpaces<E> && Resettable<E> && Steppable<E> &&
                      HasGlobalState<E>;

/// @brief An Environment that marks each agent's currently allowed actions.
///
/// Provides `std::size_t max_action_count() const` and
/// `void action_mask(std::span<std::uint8_t> mask) const`, filling
/// `num_agents() * max_action_count()` entries (1 = allowed), agent-major.
/// @tparam E Candidate environment type.
template <class E>
concept MaskedEnvironment = Environment<E> && requires(const E& e, std::span<std::uint8_t> mask) {
  { e.max_action_count() } -> std::convertible_to<std::size_t>;
  e.action_mask(mask);
};

/// @brief An Environment that reports named episode metrics (coverage, ...).
///
/// Provides `std::span<const Metric> metrics() const`, valid until the next step or reset;
/// the names and their order never change for one environment object.
/// @tparam E Candidate environment type.
template <class E>
concept ReportsMetrics = Environment<E> && requires(const E& e) {
  { e.metrics() } -> std::convertible_to<std::span<const Metric>>;
};

/// @brief The largest action count over an environment's agents (the width of a shared
/// policy's output).
/// @tparam E An Environment.
/// @param env The environment.
/// @return The maximum of `action_count(i)` over agents.
template <Environment E>
[[nodiscard]] std::size_t max_action_count(const E& env) {
  if constexpr (MaskedEnvironment<E>) {
    return env.max_action_count();
  } else {
    std::size_t best = 0;
    for (std::size_t i = 0; i < env.num_agents(); ++i) best = std::max<std::size_t>(best, env.action_count(i));
    return best;
  }
}

// ---------------------------------------------------------------------------- Diagnostics

/// @brief Fails to compile, naming the first missing part, when @p A is not an Agent.
/// @tparam A Candidate agent type.
/// @return true when A models Agent.
template <class A>
consteval bool explain_agent() {
  if constexpr (!HasAgentState<A>) {
    static_assert(HasAgentState<A>, "not an Agent: missing `using state_type = ...;`");
  } else if constexpr (!HasActionCount<A>) {
    static_assert(HasActionCount<A>, "not an Agent: missing `std::size_t action_count() const`");
  } else if constexpr (!ProposesActions<A>) {
    static_assert(ProposesActions<A>,
                  "not an Agent: missing `P propose(const state_type&, int action) const`");
  }
  return Agent<A>;
}

/// @brief Fails to compile, naming the first missing part, when @p M is not an
/// ObservationModel of @p W.
/// @tparam M Candidate model type.
/// @tparam W World type.
/// @return true when M models ObservationModel<W>.
template <class M, class W>
consteval bool explain_observation_model() {
  if constexpr (!HasObservationSize<M, W>) {
    static_assert(HasObservationSize<M, W>,
                  "not an ObservationModel: missing `std::size_t observation_size(const World&) const`");
  } else if constexpr (!WritesObservation<M, W>) {
    static_assert(WritesObservation<M, W>,
                  "not an ObservationModel: missing `void observe(const World&, std::size_t agent, "
                  "std::span<float> out) const`");
  }
  return ObservationModel<M, W>;
}

/// @brief Fails to compile with a readable message when @p R is not a RewardSpec of @p T.
/// @tparam R Candidate reward type.
/// @tparam T Transition type.
/// @return true when R models RewardSpec<T>.
template <class R, class T>
consteval bool explain_reward_spec() {
  static_assert(RewardSpec<R, T>,
                "not a RewardSpec: missing `double operator()(const Transition&, std::size_t agent) const`");
  return RewardSpec<R, T>;
}

/// @brief Fails to compile, naming the first missing part, when @p E is not an Environment.
/// @tparam E Candidate environment type.
/// @return true when E models Environment.
template <class E>
consteval bool explain_environment() {
  if constexpr (!HasAgentCount<E>) {
    static_assert(HasAgentCount<E>, "not an Environment: missing `std::size_t num_agents() const`");
  } else if constexpr (!HasSpaces<E>) {
    static_assert(HasSpaces<E>,
                  "not an Environment: missing one of `observation_size() const`, `state_size() const`, "
                  "`action_count(std::size_t agent) const`");
  } else if constexpr (!Resettable<E>) {
    static_assert(Resettable<E>,
                  "not an Environment: missing `void reset(std::uint64_t seed, std::span<float> observations)`");
  } else if constexpr (!Steppable<E>) {
    static_assert(Steppable<E>,
                  "not an Environment: missing `StepOutcome step(std::span<const int> joint_action, "
                  "std::span<float> observations, std::span<float> rewards)`");
  } else if constexpr (!HasGlobalState<E>) {
    static_assert(HasGlobalState<E>, "not an Environment: missing `void state(std::span<float> out) const`");
  }
  return Environment<E>;
}

}  // namespace decpomdp
