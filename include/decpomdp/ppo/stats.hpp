/// @file stats.hpp
/// @brief What one PPO iteration reports: the episodes it finished, the update's losses
/// and diagnostics, and the running totals.
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include "decpomdp/episodes.hpp"
#include "decpomdp/reflect.hpp"

namespace decpomdp::ppo {

using decpomdp::EpisodeAccumulator;
using decpomdp::EpisodeStats;

/// @brief Losses and diagnostics of one update, averaged over its gradient steps' samples.
struct UpdateStats {
  double policy_loss = 0.0;        ///< clipped surrogate loss
  double value_loss = 0.0;         ///< value loss (before value_coef)
  double entropy = 0.0;            ///< policy entropy in nats
  double approx_kl = 0.0;          ///< approximate KL(old || new)
  double clip_fraction = 0.0;      ///< share of samples whose ratio left the clip range
  double actor_grad_norm = 0.0;    ///< mean actor gradient norm before clipping
  double critic_grad_norm = 0.0;   ///< mean critic gradient norm before clipping
  double explained_variance = 0.0; ///< 1 - Var(returns - values) / Var(returns) of the batch (0 if returns are constant)
  std::uint64_t gradient_steps = 0;  ///< minibatches applied (over all networks)
  std::uint64_t epochs = 0;        ///< epochs completed (fewer than configured after a KL stop)

  /// @brief The `progress.csv` columns (gradient_steps is not one).
  static constexpr std::array<reflect::Help, 9> help{{
      {"policy_loss", "clipped surrogate loss"},
      {"value_loss", "value loss (before value_coef)"},
      {"entropy", "policy entropy in nats"},
      {"approx_kl", "approximate KL(old || new)"},
      {"clip_fraction", "share of samples whose ratio left the clip range"},
      {"actor_grad_norm", "mean actor gradient norm before clipping"},
      {"critic_grad_norm", "mean critic gradient norm before clipping"},
      {"explained_variance", "1 - Var(returns - values) / Var(returns) of the batch"},
      {"epochs", "epochs completed (fewer than configured after a KL stop)"},
  }};
};

}  // namespace decpomdp::ppo

/// @cond ADAPTATION
BOOST_HANA_ADAPT_STRUCT(decpomdp::ppo::UpdateStats, policy_loss, value_loss, entropy, approx_kl, clip_fraction,
                        actor_grad_norm, critic_grad_norm, explained_variance, epochs);
/// @endcond

namespace decpomdp::ppo {

static_assert(reflect::help_matches<UpdateStats>(), "UpdateStats::help must list every column once, in order");

/// @brief What one PPO iteration reports.
using IterationReport = IterationReportOf<UpdateStats>;

/// @brief What ppo::PPO::train reports while it runs (the Algorithm concept's callbacks).
struct Callbacks {
  std::function<void(const IterationReport&)> on_iteration;  ///< after every iteration
  std::function<bool()> should_stop;                         ///< polled between iterations; true stops
};

}  // namespace decpomdp::ppo
