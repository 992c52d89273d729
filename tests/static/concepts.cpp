// Compile-only: if this file compiles, every concept accepts its model and rejects the
// near misses.
#include <decpomdp/compose.hpp>
#include <decpomdp/concepts.hpp>
#include <decpomdp/mappo.hpp>
#include <decpomdp/reward.hpp>

#include "models.hpp"
#include "ring.hpp"

using namespace models;

// Agent
static_assert(decpomdp::Agent<GoodAgent>);
static_assert(decpomdp::explain_agent<GoodAgent>());
static_assert(!decpomdp::Agent<AgentWithoutPropose>);
static_assert(!decpomdp::Agent<AgentWithoutState>);
static_assert(!decpomdp::Agent<int>);
static_assert(!decpomdp::MaskedAgent<GoodAgent>);

// ObservationModel
static_assert(decpomdp::ObservationModel<GoodObservation, World>);
static_assert(decpomdp::explain_observation_model<GoodObservation, World>());
static_assert(!decpomdp::ObservationModel<ObservationNotConst, World>);
static_assert(!decpomdp::ObservationModel<GoodObservation, int>);
static_assert(!decpomdp::StateModel<GoodObservation, World>);
static_assert(decpomdp::StateModel<GoodStateModel, World>);

// RewardSpec
static_assert(decpomdp::RewardSpec<GoodTerm, T>);
static_assert(decpomdp::RewardSpec<decpomdp::reward::Sum<GoodTerm>, T>);
static_assert(decpomdp::explain_reward_spec<GoodTerm, T>());
static_assert(!decpomdp::RewardSpec<RewardWrongOrder, T>);
static_assert(!decpomdp::RewardSpec<GoodTerm, decpomdp::Transition<int>>);

// Environment
static_assert(decpomdp::Environment<GoodEnv>);
static_assert(decpomdp::explain_environment<GoodEnv>());
static_assert(!decpomdp::Environment<EnvWithoutState>);
static_assert(!decpomdp::Environment<EnvWithBoolStep>);
static_assert(!decpomdp::MaskedEnvironment<GoodEnv>);
static_assert(decpomdp::MaskedEnvironment<MaskedEnv>);
static_assert(!decpomdp::ReportsMetrics<GoodEnv>);
static_assert(decpomdp::Environment<ring::RingEnv>);
static_assert(decpomdp::MaskedEnvironment<ring::RingEnv>);
static_assert(decpomdp::ReportsMetrics<ring::RingEnv>);

// Algorithm
static_assert(decpomdp::Algorithm<GoodAlgorithm, GoodEnv>);
static_assert(decpomdp::explain_algorithm<GoodAlgorithm, GoodEnv>());
static_assert(!decpomdp::Algorithm<AlgorithmWithoutUpdateType, GoodEnv>);
static_assert(!decpomdp::Algorithm<AlgorithmWithOtherReport, GoodEnv>);
static_assert(!decpomdp::Algorithm<GoodAlgorithm, EnvWithoutState>);
static_assert(decpomdp::Algorithm<decpomdp::MAPPO, ring::RingEnv>);
static_assert(decpomdp::Algorithm<decpomdp::IPPO, ring::RingEnv>);
static_assert(decpomdp::SpreadsOver<decpomdp::MAPPO> && decpomdp::StartsFromActors<decpomdp::MAPPO>);
static_assert(!decpomdp::SpreadsOver<GoodAlgorithm> && !decpomdp::StartsFromActors<GoodAlgorithm>);
