/// @file stats.hpp
/// @brief Aggregate scores of several training runs the way Agarwal et al. (2021,
/// "Deep RL at the Edge of the Statistical Precipice") and marl-eval recommend: the mean
/// and the interquartile mean (IQM) over all runs x tasks, each with a stratified
/// percentile-bootstrap confidence interval (runs are resampled within each task).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <vector>

#include "decpomdp/random.hpp"

namespace decpomdp::stats {

/// @brief Scores indexed [task][run]: one score per run on each task (e.g. the mean
/// coverage of a training seed on a test map). Tasks may have different run counts.
using ScoreTable = std::vector<std::vector<double>>;

/// @brief A confidence interval.
struct Interval {
  double low = 0.0;   ///< lower end
  double high = 0.0;  ///< upper end
};

/// @brief A point estimate with its confidence interval.
struct Estimate {
  double value = 0.0;  ///< the statistic on all the scores
  Interval interval;   ///< the bootstrap interval
};

/// @brief The arithmetic mean.
/// @param values The values (not empty).
/// @return Their mean.
/// @throws std::invalid_argument if @p values is empty.
[[nodiscard]] inline double mean(std::span<const double> values) {
  if (values.empty()) throw std::invalid_argument("stats::mean: no values");
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

/// @brief The interquartile mean: the mean of the values left after removing the lowest
/// and the highest floor(n / 4) (scipy's trim_mean with 0.25, as rliable computes it).
/// @param values The values (not empty).
/// @return The IQM.
/// @throws std::invalid_argument if @p values is empty.
[[nodiscard]] inline double interquartile_mean(std::span<const double> values) {
  if (values.empty()) throw std::invalid_argument("stats::interquartile_mean: no values");
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  const std::size_t cut = sorted.size() / 4;
  return mean(std::span<const double>(sorted).subspan(cut, sorted.size() - 2 * cut));
}

/// @brief A statistic of a flat sample of scores.
using Statistic = std::function<double(std::span<const double>)>;

/// @brief The statistic on all scores of a table and its stratified percentile-bootstrap
/// interval: each resample draws, for every task, as many runs as it has, with
/// replacement, and applies the statistic to the pooled draw.
/// @param scores Scores [task][run]; every task needs at least one run.
/// @param statistic The statistic (e.g. mean or interquartile_mean).
/// @param confidence The interval's coverage, in (0, 1).
/// @param resamples Bootstrap resamples (at least 1).
/// @param seed The resampling seed: the same seed gives the same interval.
/// @return The estimate.
/// @throws std::invalid_argument on an empty table or task, or a bad confidence or resample count.
[[nodiscard]] inline Estimate stratified_bootstrap(const ScoreTable& scores, const Statistic& statistic,
                                                   double confidence = 0.95, std::size_t resamples = 10'000,
                                                   std::uint64_t seed = 0) {
  if (scores.empty()) throw std::invalid_argument("stats::stratified_bootstrap: no tasks");
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("stats::stratified_bootstrap: confidence must lie in (0, 1)");
  }
  if (resamples == 0) throw std::invalid_argument("stats::stratified_bootstrap: resamples must be at least 1");
  std::vector<double> pooled;
  for (const std::vector<double>& task : scores) {
    if (task.empty()) throw std::invalid_argument("stats::stratified_bootstrap: a task has no runs");
    pooled.insert(pooled.end(), task.begin(), task.end());
  }
  Estimate out;
  out.value = statistic(pooled);

  Rng rng(seed);
  std::vector<double> draws(resamples);
  for (double& draw : draws) {
    std::size_t at = 0;
    for (const std::vector<double>& task : scores) {
      for (std::size_t r = 0; r < task.size(); ++r) pooled[at++] = task[rng.uniform_int(task.size())];
    }
    draw = statistic(pooled);
  }
  std::sort(draws.begin(), draws.end());
  // Percentile interval with linear interpolation between order statistics (numpy's default).
  const auto quantile = [&](double q) {
    const double position = q * static_cast<double>(draws.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(position));
    const std::size_t above = std::min(below + 1, draws.size() - 1);
    return draws[below] + (position - static_cast<double>(below)) * (draws[above] - draws[below]);
  };
  const double tail = (1.0 - confidence) / 2.0;
  out.interval = {quantile(tail), quantile(1.0 - tail)};
  return out;
}

/// @brief The mean and the IQM of a score table, each with its interval.
struct Aggregate {
  Estimate mean;  ///< mean over all runs x tasks
  Estimate iqm;   ///< interquartile mean over all runs x tasks
};

/// @brief Mean and IQM of a score table with stratified bootstrap intervals.
/// @param scores Scores [task][run].
/// @param confidence The intervals' coverage.
/// @param resamples Bootstrap resamples.
/// @param seed The resampling seed.
/// @return Both estimates.
[[nodiscard]] inline Aggregate aggregate(const ScoreTable& scores, double confidence = 0.95,
                                         std::size_t resamples = 10'000, std::uint64_t seed = 0) {
  return {stratified_bootstrap(scores, mean, confidence, resamples, seed),
          stratified_bootstrap(scores, interquartile_mean, confidence, resamples, seed)};
}

}  // namespace decpomdp::stats
