#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/train/compare.hpp>

#include "common.hpp"

namespace train = decpomdp::train;

namespace {

// Two rows on two tasks, one metric: row "a" scores 10 / 20 on task 1 and 30 / 50 on task 2
// (the runs' episode means), row "b" 0 everywhere.
train::Comparison two_rows() {
  train::Comparison c;
  c.environment = "env";
  c.metrics = {{"return", "return"}};
  c.tasks = {"t1", "t2"};
  train::ComparisonRow a{"a", true, {100, 200}, {}};
  a.episodes = {{{{9, 11}}, {{30}}}, {{{20, 20}}, {{40, 60}}}};  // [run][task][metric] -> episodes
  train::ComparisonRow b{"b", false, {}, {}};
  b.episodes = {{{{0}}, {{0}}}, {{{0}}, {{0}}}};
  c.rows = {a, b};
  return c;
}

}  // namespace

TEST_CASE("A comparison scores each run by its mean over the episodes of a task", "[train][compare]") {
  const train::Comparison c = two_rows();
  CHECK(train::score_table(c.rows[0], 0) == decpomdp::stats::ScoreTable{{10, 20}, {30, 50}});
  const nlohmann::ordered_json rows = train::comparison_rows_json(c);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0]["return"]["mean"]["value"] == Approx(27.5));
  CHECK(rows[0]["timesteps"] == nlohmann::json{100, 200});
  CHECK(rows[1]["kind"] == "baseline");
  const std::vector<double> ci = rows[0]["return"]["mean"]["ci95"];
  CHECK(ci[0] <= 27.5);
  CHECK(ci[1] >= 27.5);
  CHECK(ci[0] >= 10);  // every resample is a mean of four of the scores
  CHECK(ci[1] <= 50);
  const std::string table = train::comparison_table(c);
  CHECK_THAT(table, Catch::Contains("| a | 2 | 27.50 ["));
  CHECK_THAT(table, Catch::Contains("| b | 2 | 0.00 [0.00, 0.00] | 0.00 [0.00, 0.00] |"));
}

TEST_CASE("A performance profile is the share of run x task scores above each threshold", "[train][compare]") {
  const train::Profile p = train::performance_profile({{10, 20}, {30, 50}}, {0, 15, 30, 50});
  CHECK(p.curve.y == std::vector<double>{1.0, 0.75, 0.25, 0.0});
  for (std::size_t i = 0; i < p.curve.y.size(); ++i) {
    CHECK(p.curve.low[i] <= p.curve.y[i]);
    CHECK(p.curve.high[i] >= p.curve.y[i]);
  }
  // The thresholds span every row's scores.
  const std::vector<double> tau = train::profile_thresholds(two_rows(), 0, 6);
  CHECK(tau == std::vector<double>{0, 10, 20, 30, 40, 50});
}

TEST_CASE("marl-eval's layout holds every episode of every run", "[train][compare]") {
  const nlohmann::ordered_json j = train::marl_eval_json(two_rows());
  CHECK(j["env"]["t2"]["a"]["run_2"]["step_0"]["step_count"] == 200);
  CHECK(j["env"]["t2"]["a"]["run_2"]["absolute_metrics"]["episode_return"] == nlohmann::json{40.0, 60.0});
  CHECK(j["env"]["t1"]["b"]["run_1"]["step_0"]["step_count"] == 0);
}

TEST_CASE("A comparison that does not fit its metrics and tasks is refused by name", "[train][compare]") {
  train::Comparison c = two_rows();
  c.rows[1].episodes[1].pop_back();
  CHECK_THROWS_WITH(train::comparison_table(c), Catch::Contains("row 'b', run 2") && Catch::Contains("1 tasks, expected 2"));
  c = two_rows();
  c.rows[0].episodes[0][1][0].clear();
  CHECK_THROWS_WITH(train::comparison_rows_json(c), Catch::Contains("row 'a', run 1, task 't2'"));
  c = two_rows();
  c.rows[0].timesteps.pop_back();
  CHECK_THROWS_WITH(train::marl_eval_json(c), Catch::Contains("one timestep count per run"));
}

TEST_CASE("A seed band averages the runs at the timesteps all of them logged", "[train][compare]") {
  const auto dir = testing::fresh_dir("seed_band");
  for (const auto& [name, rows] : {std::pair{"s1", "100,1\n200,3\n300,5\n"}, std::pair{"s2", "100,3\n200,5\n"}}) {
    std::filesystem::create_directories(dir / name);
    std::ofstream(dir / name / "progress.csv") << "timesteps,mean_return\n" << rows;
  }
  const train::Curve band = train::seed_band("algo", {dir / "s1", dir / "s2"}, "mean_return", 1);
  CHECK(band.label == "algo");
  CHECK(band.x == std::vector<double>{100, 200});
  CHECK(band.y == std::vector<double>{2, 4});
  CHECK(band.low[0] >= 1);
  CHECK(band.high[0] <= 3);
  CHECK(train::running_mean({1, 3, 5, 7}, 2) == std::vector<double>{1, 2, 4, 6});
}
