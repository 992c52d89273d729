/// @file episodes.hpp
/// @brief What any learning algorithm reports of one iteration: the episodes that ended
/// (EpisodeStats, built by EpisodeAccumulator), its own update statistics and the running
/// totals (IterationReportOf). train::Trainer writes them to `progress.csv`.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "decpomdp/types.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp {

/// @brief Episodes that ended within some span (an iteration, an evaluation).
struct EpisodeStats {
  std::uint64_t episodes = 0;   ///< how many ended
  double mean_return = 0.0;     ///< mean total return (summed over agents and steps)
  double min_return = 0.0;      ///< lowest return
  double max_return = 0.0;      ///< highest return
  double mean_length = 0.0;     ///< mean length in steps
  std::size_t metric_count = 0; ///< how many entries of `metrics` are set
  std::array<Metric, EpisodeRecord::max_metrics> metrics{};  ///< each reported metric's mean at episode end
};

/// @brief Builds EpisodeStats one episode at a time (sums in episode order).
class EpisodeAccumulator {
 public:
  /// @brief Adds one finished episode.
  /// @param record The episode's record.
  void add(const EpisodeRecord& record) {
    if (count_ == 0) {
      min_ = max_ = record.total_return;
      metric_count_ = record.metric_count;
      for (std::size_t m = 0; m < metric_count_; ++m) names_[m] = record.metrics[m].name;
    }
    ++count_;
    sum_return_ += record.total_return;
    min_ = std::min(min_, record.total_return);
    max_ = std::max(max_, record.total_return);
    sum_length_ += static_cast<double>(record.length);
    for (std::size_t m = 0; m < std::min(metric_count_, record.metric_count); ++m) sums_[m] += record.metrics[m].value;
  }
  /// @brief The statistics of the episodes added so far.
  /// @return Means (all zero when none ended).
  [[nodiscard]] EpisodeStats stats() const {
    EpisodeStats s;
    s.episodes = count_;
    s.metric_count = metric_count_;
    if (count_ == 0) return s;
    const auto n = static_cast<double>(count_);
    s.mean_return = sum_return_ / n;
    s.min_return = min_;
    s.max_return = max_;
    s.mean_length = sum_length_ / n;
    for (std::size_t m = 0; m < metric_count_; ++m) s.metrics[m] = Metric{names_[m], sums_[m] / n};
    return s;
  }
  /// @brief Forgets all episodes.
  void clear() { *this = EpisodeAccumulator{}; }

 private:
  std::uint64_t count_ = 0;
  double sum_return_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
  double sum_length_ = 0.0;
  std::size_t metric_count_ = 0;
  std::array<std::string_view, EpisodeRecord::max_metrics> names_{};
  std::array<double, EpisodeRecord::max_metrics> sums_{};
};

/// @brief What one iteration (collection + update) of an algorithm reports.
/// @tparam Update The algorithm's update statistics: a reflected struct (reflect.hpp), one
/// `progress.csv` column per field.
template <class Update>
struct IterationReportOf {
  std::uint64_t iteration = 0;   ///< iterations completed, this one included
  std::uint64_t timesteps = 0;   ///< joint environment steps so far (all environments)
  std::uint64_t episodes = 0;    ///< training episodes finished so far
  EpisodeStats training;         ///< the episodes that ended during this iteration
  Update update;                 ///< the update
  double collect_seconds = 0.0;  ///< wall-clock time collecting
  double update_seconds = 0.0;   ///< wall-clock time updating
};

}  // namespace decpomdp
