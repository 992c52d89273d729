/// @file compose.hpp
/// @brief An Environment composed at compile time from world dynamics, Agents, an
/// ObservationModel and a RewardSpec.
///
/// The dynamics own the rules of the world (how proposals are resolved, what ends an
/// episode); each agent proposes what its action would do; the observation model and the
/// reward spec read the result. Swapping any one part is a change of one template argument.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/concepts.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/reward.hpp"

namespace decpomdp {

/// @brief World dynamics for agents of type @p A.
///
/// Minimal complete definition:
/// - `typename D::state_type` (the world state, observed by the ObservationModel) and
///   `typename D::events_type` (what a step's resolution records for the rewards);
/// - `void reset(state_type&, std::span<const A> agents, Rng&) const`: a new episode;
/// - `const typename A::state_type& agent_state(const state_type&, std::size_t agent) const`;
/// - `void apply(state_type&, std::span<const A> agents, std::span<const proposal_t<A>>,
///   events_type&, Rng&) const`: resolves all proposals at once, moves the world on and
///   overwrites the events;
/// - `StepOutcome outcome(const state_type&) const`: whether the episode is over.
///
/// Optional: `std::span<const Metric> metrics(const state_type&) const` and
/// `void action_mask(const state_type&, std::span<const A>, std::size_t agent,
/// std::span<std::uint8_t>) const`.
/// @tparam D Candidate dynamics type.
/// @tparam A Agent type.
template <class D, class A>
concept Dynamics =
    Agent<A> && requires { typename D::state_type; typename D::events_type; } &&
    requires(const D& d, typename D::state_type& s, const typename D::state_type& cs, std::span<const A> agents,
             std::span<const proposal_t<A>> proposals, typename D::events_type& events, Rng& rng, std::size_t i) {
      d.reset(s, agents, rng);
      { d.agent_state(cs, i) } -> std::convertible_to<const typename A::state_type&>;
      d.apply(s, agents, proposals, events, rng);
      { d.outcome(cs) } -> std::same_as<StepOutcome>;
    };

/// @brief An Environment made of dynamics @p D, one @p A per agent, observation model @p O
/// and reward spec @p R.
///
/// If @p O is not a StateModel, the global state is all agents' observations side by side.
/// @tparam D Dynamics.
/// @tparam A Agent type (agents may differ in their values, e.g. their settings).
/// @tparam O ObservationModel of `D::state_type`.
/// @tparam R RewardSpec of `Transition<D::state_type, D::events_type>`.
template <class D, Agent A, ObservationModel<typename D::state_type> O,
          RewardSpec<Transition<typename D::state_type, typename D::events_type>> R>
  requires Dynamics<D, A>
class Composed {
 public:
  using state_type = typename D::state_type;                       ///< world state
  using events_type = typename D::events_type;                     ///< step events
  using transition_type = Transition<state_type, events_type>;     ///< what rewards see

  /// @brief Composes an environment; the world is reset with seed 0 so sizes are known.
  /// @param dynamics The world rules.
  /// @param agents One agent per acting agent (at least one).
  /// @param observation The observation model.
  /// @param reward The reward spec.
  Composed(D dynamics, std::vector<A> agents, O observation, R reward)
      : dynamics_(std::move(dynamics)),
        agents_(std::move(agents)),
        observation_(std::move(observation)),
        reward_(std::move(reward)) {
    if (agents_.empty()) throw std::invalid_argument("Composed: needs at least one agent");
    proposals_.reserve(agents_.size());
    dynamics_.reset(state_, agents_, rng_);
    before_ = state_;
  }

  /// @brief Number of agents.
  /// @return The agent count.
  [[nodiscard]] std::size_t num_agents() const noexcept { return agents_.size(); }
  /// @brief Length of one agent's observation.
  /// @return The observation size.
  [[nodiscard]] std::size_t observation_size() const { return observation_.observation_size(state_); }
  /// @brief Length of the global state.
  /// @return The state size.
  [[nodiscard]] std::size_t state_size() const {
    if constexpr (StateModel<O, state_type>) {
      return observation_.state_size(state_);
    } else {
      return agents_.size() * observation_size();
    }
  }
  /// @brief Actions of one agent.
  /// @param agent The agent's index.
  /// @return Its action count.
  [[nodiscard]] std::size_t action_count(std::size_t agent) const { return agents_.at(agent).action_count(); }

  /// @brief Starts an episode.
  /// @param seed The episode seed.
  /// @param observations Receives the first observations (`num_agents() * observation_size()`).
  void reset(std::uint64_t seed, std::span<float> observations) {
    rng_.reseed(seed);
    dynamics_.reset(state_, agents_, rng_);
    if constexpr (requires { observation_.reset(state_); }) observation_.reset(state_);
    observe_all(observations);
  }

  /// @brief One simultaneous step of all agents.
  /// @param joint_action One action per agent, each in [0, action_count(agent)).
  /// @param observations Receives the new observations.
  /// @param rewards Receives one reward per agent.
  /// @return Whether the episode ended.
  StepOutcome step(std::span<const int> joint_action, std::span<float> observations, std::span<float> rewards) {
    before_ = state_;  // copy-assignment reuses capacity: no allocation after the first step
    proposals_.clear();
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      const int a = joint_action[i];
      if (a < 0 || static_cast<std::size_t>(a) >= agents_[i].action_count()) {
        throw std::out_of_range("Composed::step: action " + std::to_string(a) + " of agent " + std::to_string(i) +
                                " is outside [0, " + std::to_string(agents_[i].action_count()) + ")");
      }
      proposals_.push_back(agents_[i].propose(dynamics_.agent_state(state_, i), a));
    }
    dynamics_.apply(state_, agents_, proposals_, events_, rng_);
    if constexpr (requires { observation_.update(state_); }) observation_.update(state_);
    const transition_type transition{before_, joint_action, state_, events_};
    for (std::size_t i = 0; i < agents_.size(); ++i) rewards[i] = static_cast<float>(reward_(transition, i));
    observe_all(observations);
    return dynamics_.outcome(state_);
  }

  /// @brief The global state.
  /// @param out Receives `state_size()` values.
  void state(std::span<float> out) const {
    if constexpr (StateModel<O, state_type>) {
      observation_.write_state(state_, out);
    } else {
      observe_all(out);
    }
  }

  /// @brief Widest action count over the agents.
  /// @return The mask width.
  [[nodiscard]] std::size_t max_action_count() const {
    std::size_t best = 0;
    for (const A& a : agents_) best = std::max<std::size_t>(best, a.action_count());
    return best;
  }

  /// @brief Allowed actions: those beyond an agent's count are 0, then the agent's own
  /// mask (MaskedAgent), the dynamics' mask and the observation model's mask (each if it
  /// has one) apply.
  /// @param mask Receives `num_agents() * max_action_count()` flags.
  void action_mask(std::span<std::uint8_t> mask) const {
    const std::size_t width = max_action_count();
    for (std::size_t i = 0; i < agents_.size(); ++i) {
      auto row = mask.subspan(i * width, width);
      std::fill(row.begin(), row.end(), std::uint8_t{0});
      auto own = row.first(agents_[i].action_count());
      std::fill(own.begin(), own.end(), std::uint8_t{1});
      if constexpr (MaskedAgent<A>) agents_[i].action_mask(dynamics_.agent_state(state_, i), own);
      if constexpr (requires { dynamics_.action_mask(state_, std::span<const A>(agents_), i, own); }) {
        dynamics_.action_mask(state_, std::span<const A>(agents_), i, own);
      }
      if constexpr (requires { observation_.action_mask(state_, i, own); }) observation_.action_mask(state_, i, own);
    }
  }

  /// @brief The dynamics' metrics, if it reports any.
  /// @return The metrics (empty if none).
  [[nodiscard]] std::span<const Metric> metrics() const {
    if constexpr (requires { dynamics_.metrics(state_); }) {
      return dynamics_.metrics(state_);
    } else {
      return {};
    }
  }

  /// @brief The world state now.
  /// @return A const reference to it.
  [[nodiscard]] const state_type& world() const noexcept { return state_; }
  /// @brief The state before the last step.
  /// @return A const reference to it.
  [[nodiscard]] const state_type& previous_world() const noexcept { return before_; }
  /// @brief The events of the last step.
  /// @return A const reference to them.
  [[nodiscard]] const events_type& events() const noexcept { return events_; }
  /// @brief The dynamics.
  /// @return A const reference to them.
  [[nodiscard]] const D& dynamics() const noexcept { return dynamics_; }
  /// @brief The agents.
  /// @return A view of them.
  [[nodiscard]] std::span<const A> agents() const noexcept { return agents_; }
  /// @brief The observation model.
  /// @return A const reference to it.
  [[nodiscard]] const O& observation_model() const noexcept { return observation_; }
  /// @brief The reward spec.
  /// @return A const reference to it.
  [[nodiscard]] const R& reward_spec() const noexcept { return reward_; }

 private:
  void observe_all(std::span<float> out) const {
    const std::size_t size = observation_size();
    for (std::size_t i = 0; i < agents_.size(); ++i) observation_.observe(state_, i, out.subspan(i * size, size));
  }

  D dynamics_;
  std::vector<A> agents_;
  O observation_;
  R reward_;
  state_type state_{};
  state_type before_{};
  events_type events_{};
  std::vector<proposal_t<A>> proposals_;
  Rng rng_{0};
};

}  // namespace decpomdp
