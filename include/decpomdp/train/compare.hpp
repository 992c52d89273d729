/// @file compare.hpp
/// @brief Comparing algorithms over seeds and evaluation tasks, for any environment: the
/// scores of every row (an algorithm's runs, or a baseline) on every task, their mean and
/// interquartile mean with stratified bootstrap intervals, performance profiles, learning
/// curves with bands over seeds, a Markdown table and marl-eval's JSON layout. `smorphi
/// compare` and `dpomdp compare` are built on it.
///
/// @code
/// decpomdp::train::Comparison c;
/// c.environment = "ring";
/// c.metrics = {{"return", "return"}};
/// c.tasks = {"ring-3"};
/// c.rows.push_back({"mappo", true, {40960, 40960}, {}});
/// c.rows[0].episodes = {{{{28.9, 29.0}}}, {{{28.7, 28.8}}}};  // [run][task][metric] -> episodes
/// std::cout << decpomdp::train::comparison_table(c);
/// @endcode
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/stats.hpp"
#include "decpomdp/train/curves.hpp"

namespace decpomdp::train {

/// @brief One compared metric: its key in the JSON files and its heading in the table.
struct ComparedMetric {
  std::string name;     ///< key (e.g. "coverage"); "return" is marl-eval's `episode_return`
  std::string heading;  ///< table heading (e.g. "coverage %")
};

/// @brief One row of a comparison: an algorithm's training runs, or a baseline evaluated
/// with as many evaluation seeds as the algorithms have runs.
struct ComparisonRow {
  std::string name;                       ///< the algorithm or baseline
  bool learned = false;                   ///< trained runs (else a baseline)
  std::vector<std::uint64_t> timesteps;   ///< per run: its training budget (learned rows)
  /// [run][task][metric] -> the metric's value in each evaluation episode.
  std::vector<std::vector<std::vector<std::vector<double>>>> episodes;
};

/// @brief A comparison: the metrics, the evaluation tasks and the rows.
struct Comparison {
  std::string environment;              ///< marl-eval's environment name
  std::vector<ComparedMetric> metrics;  ///< what every episode reports
  std::vector<std::string> tasks;       ///< evaluation tasks (maps, problems)
  std::vector<ComparisonRow> rows;      ///< algorithms and baselines
  double confidence = 0.95;             ///< the intervals' coverage
};

/// @brief Checks that every row has, for every run and task, one list of episodes per
/// metric, all of the same length and not empty.
/// @param c The comparison.
/// @throws std::invalid_argument naming the row, run and task that does not fit.
inline void validate(const Comparison& c) {
  if (c.metrics.empty() || c.tasks.empty()) throw std::invalid_argument("Comparison: needs metrics and tasks");
  for (const ComparisonRow& row : c.rows) {
    if (row.episodes.empty()) throw std::invalid_argument("Comparison: row '" + row.name + "' has no runs");
    for (std::size_t r = 0; r < row.episodes.size(); ++r) {
      const auto where = [&](std::size_t t) {
        return "Comparison: row '" + row.name + "', run " + std::to_string(r + 1) +
               (t < c.tasks.size() ? ", task '" + c.tasks[t] + "'" : std::string());
      };
      if (row.episodes[r].size() != c.tasks.size()) {
        throw std::invalid_argument(where(c.tasks.size()) + ": " + std::to_string(row.episodes[r].size()) +
                                    " tasks, expected " + std::to_string(c.tasks.size()));
      }
      for (std::size_t t = 0; t < c.tasks.size(); ++t) {
        const auto& metrics = row.episodes[r][t];
        if (metrics.size() != c.metrics.size() || metrics.front().empty() ||
            std::any_of(metrics.begin(), metrics.end(), [&](const auto& m) { return m.size() != metrics.front().size(); })) {
          throw std::invalid_argument(where(t) + ": expected " + std::to_string(c.metrics.size()) +
                                      " metrics with the same, positive number of episodes");
        }
      }
    }
    if (row.learned && row.timesteps.size() != row.episodes.size()) {
      throw std::invalid_argument("Comparison: row '" + row.name + "' needs one timestep count per run");
    }
  }
}

/// @brief A row's scores of one metric: [task][run] -> the run's mean over its episodes.
/// @param row The row.
/// @param metric The metric's index.
/// @return The score table (stats.hpp).
[[nodiscard]] inline stats::ScoreTable score_table(const ComparisonRow& row, std::size_t metric) {
  const std::size_t tasks = row.episodes.front().size();
  stats::ScoreTable table(tasks);
  for (std::size_t t = 0; t < tasks; ++t) {
    for (const auto& run : row.episodes) table[t].push_back(stats::mean(run[t][metric]));
  }
  return table;
}

/// @brief A performance profile (Agarwal et al. 2021): for each threshold, the share of
/// run x task scores above it, with a stratified bootstrap band.
struct Profile {
  std::vector<double> thresholds;  ///< increasing
  Curve curve;                     ///< x = thresholds, y = share above, low/high = the band
};

/// @brief The performance profile of a score table.
/// @param scores Scores [task][run].
/// @param thresholds The thresholds.
/// @param confidence The band's coverage.
/// @param resamples Bootstrap resamples.
/// @param seed The resampling seed.
/// @return The profile (label empty).
[[nodiscard]] inline Profile performance_profile(const stats::ScoreTable& scores, const std::vector<double>& thresholds,
                                                 double confidence = 0.95, std::size_t resamples = 2000,
                                                 std::uint64_t seed = 0) {
  Profile p;
  p.thresholds = thresholds;
  p.curve.x = thresholds;
  for (double tau : thresholds) {
    const auto above = [tau](std::span<const double> v) {
      return static_cast<double>(std::count_if(v.begin(), v.end(), [tau](double x) { return x > tau; })) /
             static_cast<double>(v.size());
    };
    const stats::Estimate e = stats::stratified_bootstrap(scores, above, confidence, resamples, seed);
    p.curve.y.push_back(e.value);
    p.curve.low.push_back(e.interval.low);
    p.curve.high.push_back(e.interval.high);
  }
  return p;
}

/// @brief Thresholds spanning every row's scores of a metric: @p count evenly spaced
/// values from the lowest score to the highest.
/// @param c The comparison.
/// @param metric The metric's index.
/// @param count How many (at least 2).
/// @return The thresholds.
[[nodiscard]] inline std::vector<double> profile_thresholds(const Comparison& c, std::size_t metric,
                                                            std::size_t count = 21) {
  double lo = 0.0, hi = 0.0;
  bool first = true;
  for (const ComparisonRow& row : c.rows) {
    for (const auto& task : score_table(row, metric)) {
      for (double s : task) {
        lo = first ? s : std::min(lo, s);
        hi = first ? s : std::max(hi, s);
        first = false;
      }
    }
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(count - 1));
  }
  return out;
}

/// @brief "V [LO, HI]" with two decimals.
/// @param e An estimate.
/// @return The text.
[[nodiscard]] inline std::string format_estimate(const stats::Estimate& e) {
  char text[96];
  std::snprintf(text, sizeof text, "%.2f [%.2f, %.2f]", e.value, e.interval.low, e.interval.high);
  return text;
}

/// @brief The rows as JSON: per row its name, kind, runs (and timesteps), and per metric
/// the mean and IQM (`value`, `ci95`), the scores by task and the performance profile.
/// @param c The comparison (validated).
/// @return One object per row, in order.
[[nodiscard]] inline nlohmann::ordered_json comparison_rows_json(const Comparison& c) {
  validate(c);
  const auto estimate = [](const stats::Estimate& e) {
    return nlohmann::ordered_json{{"value", e.value}, {"ci95", {e.interval.low, e.interval.high}}};
  };
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const ComparisonRow& row : c.rows) {
    nlohmann::ordered_json j;
    j["name"] = row.name;
    j["kind"] = row.learned ? "learned" : "baseline";
    j["runs"] = row.episodes.size();
    if (row.learned) j["timesteps"] = row.timesteps;
    for (std::size_t m = 0; m < c.metrics.size(); ++m) {
      const stats::ScoreTable s = score_table(row, m);
      const stats::Aggregate a = stats::aggregate(s, c.confidence);
      const Profile p = performance_profile(s, profile_thresholds(c, m), c.confidence);
      j[c.metrics[m].name] = {{"mean", estimate(a.mean)},
                              {"iqm", estimate(a.iqm)},
                              {"scores_by_task", s},
                              {"profile", {{"thresholds", p.thresholds}, {"share_above", p.curve.y},
                                           {"ci95_low", p.curve.low}, {"ci95_high", p.curve.high}}}};
    }
    rows.push_back(std::move(j));
  }
  return rows;
}

/// @brief The episodes in marl-eval's raw-data layout:
/// `{environment: {task: {row: {"run_K": {"step_0": {...}, "absolute_metrics": {...}}}}}}`.
/// @param c The comparison (validated).
/// @return The JSON.
[[nodiscard]] inline nlohmann::ordered_json marl_eval_json(const Comparison& c) {
  validate(c);
  nlohmann::ordered_json marl;
  for (const ComparisonRow& row : c.rows) {
    for (std::size_t t = 0; t < c.tasks.size(); ++t) {
      for (std::size_t r = 0; r < row.episodes.size(); ++r) {
        nlohmann::ordered_json values;
        values["step_count"] = row.learned ? row.timesteps[r] : 0;
        for (std::size_t m = 0; m < c.metrics.size(); ++m) {
          const std::string& name = c.metrics[m].name;
          values[name == "return" ? "episode_return" : name] = row.episodes[r][t][m];
        }
        nlohmann::ordered_json run;
        run["step_0"] = values;
        values.erase("step_count");
        run["absolute_metrics"] = values;
        marl[c.environment][c.tasks[t]][row.name]["run_" + std::to_string(r + 1)] = run;
      }
    }
  }
  return marl;
}

/// @brief The Markdown table: per row its run count and, per metric, the mean and the IQM
/// with their intervals.
/// @param c The comparison (validated).
/// @return The table.
[[nodiscard]] inline std::string comparison_table(const Comparison& c) {
  validate(c);
  std::ostringstream table;
  table << "| | runs";
  for (std::size_t m = 0; m < c.metrics.size(); ++m) {
    table << " | " << c.metrics[m].heading << (m == 0 ? " (mean [95 % CI])" : "") << " | IQM";
  }
  table << " |\n|---|---";
  for (std::size_t m = 0; m < c.metrics.size(); ++m) table << "|---|---";
  table << "|\n";
  for (const ComparisonRow& row : c.rows) {
    table << "| " << row.name << " | " << row.episodes.size();
    for (std::size_t m = 0; m < c.metrics.size(); ++m) {
      const stats::Aggregate a = stats::aggregate(score_table(row, m), c.confidence);
      table << " | " << format_estimate(a.mean) << " | " << format_estimate(a.iqm);
    }
    table << " |\n";
  }
  return table.str();
}

/// @brief The performance profiles of one metric, one curve per row, as a chart.
/// @param c The comparison (validated).
/// @param metric The metric's index.
/// @return The chart.
[[nodiscard]] inline Chart profile_chart(const Comparison& c, std::size_t metric) {
  Chart chart{"performance profile: share of runs x tasks with " + c.metrics[metric].heading + " above tau",
              c.metrics[metric].heading + " threshold tau",
              {}};
  const std::vector<double> thresholds = profile_thresholds(c, metric);
  for (const ComparisonRow& row : c.rows) {
    Curve curve = performance_profile(score_table(row, metric), thresholds, c.confidence).curve;
    curve.label = row.name;
    chart.curves.push_back(std::move(curve));
  }
  return chart;
}

/// @brief Running mean over the last @p window points, so that noisy per-iteration values
/// read as a curve.
/// @param v The values.
/// @param window Points averaged (at least 1).
/// @return One mean per point.
[[nodiscard]] inline std::vector<double> running_mean(const std::vector<double>& v, std::size_t window) {
  std::vector<double> out(v.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= window) sum -= v[i - window];
    out[i] = sum / static_cast<double>(std::min(i + 1, window));
  }
  return out;
}

/// @brief A learning curve over seeds: a progress.csv column of every run (smoothed by a
/// running mean), their mean at the timesteps every run logged, with a bootstrap band.
/// @param label The legend entry.
/// @param runs The run folders (at least one).
/// @param column The progress.csv column.
/// @param smoothing The running mean's window.
/// @param confidence The band's coverage.
/// @return The curve.
/// @throws std::runtime_error if a progress.csv cannot be read or lacks the column.
[[nodiscard]] inline Curve seed_band(const std::string& label, const std::vector<std::filesystem::path>& runs,
                                     const std::string& column, std::size_t smoothing, double confidence = 0.95) {
  std::vector<Curve> per_seed;
  for (const std::filesystem::path& dir : runs) {
    Curve c = progress_column(dir / "progress.csv", column);
    c.y = running_mean(c.y, smoothing);
    per_seed.push_back(std::move(c));
  }
  Curve band;
  band.label = label;
  const Curve& first = per_seed.front();
  for (std::size_t i = 0; i < first.x.size(); ++i) {
    stats::ScoreTable values(1);
    for (const Curve& c : per_seed) {
      const auto at = std::find(c.x.begin(), c.x.end(), first.x[i]);
      if (at == c.x.end()) break;
      values[0].push_back(c.y[static_cast<std::size_t>(at - c.x.begin())]);
    }
    if (values[0].size() != per_seed.size()) continue;
    const stats::Estimate e = stats::stratified_bootstrap(values, stats::mean, confidence, 2000, i);
    band.x.push_back(first.x[i]);
    band.y.push_back(e.value);
    band.low.push_back(e.interval.low);
    band.high.push_back(e.interval.high);
  }
  return band;
}

}  // namespace decpomdp::train
