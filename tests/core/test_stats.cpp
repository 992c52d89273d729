#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/random.hpp>
#include <decpomdp/stats.hpp>

namespace stats = decpomdp::stats;

namespace {

double mean_of(std::span<const double> v) { return stats::mean(v); }

}  // namespace

TEST_CASE("mean and interquartile mean", "[stats]") {
  const std::vector<double> four{1, 2, 3, 4};
  CHECK(stats::mean(four) == 2.5);
  // n = 8: drop two from each end.
  const std::vector<double> eight{8, 1, 7, 2, 6, 3, 5, 4};
  CHECK(stats::interquartile_mean(eight) == 4.5);
  // n = 5: drop one from each end, so an outlier has no weight.
  const std::vector<double> five{1, 2, 3, 4, 100};
  CHECK(stats::interquartile_mean(five) == 3.0);
  // n = 3: nothing is dropped.
  const std::vector<double> three{1, 2, 6};
  CHECK(stats::interquartile_mean(three) == 3.0);
  CHECK_THROWS_AS(stats::mean(std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(stats::interquartile_mean(std::vector<double>{}), std::invalid_argument);
}

TEST_CASE("the bootstrap interval of constant scores is the constant", "[stats]") {
  const stats::ScoreTable scores{{3, 3, 3}, {3, 3}};
  const stats::Estimate e = stats::stratified_bootstrap(scores, mean_of, 0.95, 500, 1);
  CHECK(e.value == 3.0);
  CHECK(e.interval.low == 3.0);
  CHECK(e.interval.high == 3.0);
}

TEST_CASE("the bootstrap resamples runs within each task", "[stats]") {
  // Every run scores 0 on task 0 and 1 on task 1: a stratified resample always holds two
  // of each, so the mean never moves; pooling the tasks before resampling would move it.
  const stats::ScoreTable scores{{0, 0}, {1, 1}};
  const stats::Estimate e = stats::stratified_bootstrap(scores, mean_of, 0.95, 2000, 7);
  CHECK(e.value == 0.5);
  CHECK(e.interval.low == 0.5);
  CHECK(e.interval.high == 0.5);
}

TEST_CASE("bootstrap intervals are reproducible, contain the estimate and narrow with more runs", "[stats]") {
  decpomdp::Rng rng(11);
  const auto draw = [&](std::size_t runs) {
    stats::ScoreTable t(3);
    for (auto& task : t) {
      for (std::size_t r = 0; r < runs; ++r) task.push_back(rng.normal());
    }
    return t;
  };
  const stats::ScoreTable small = draw(5);
  const stats::ScoreTable large = draw(80);
  const stats::Aggregate a = stats::aggregate(small, 0.95, 2000, 3);
  const stats::Aggregate again = stats::aggregate(small, 0.95, 2000, 3);
  CHECK(a.mean.interval.low == again.mean.interval.low);
  CHECK(a.iqm.interval.high == again.iqm.interval.high);
  CHECK(stats::aggregate(small, 0.95, 2000, 4).mean.interval.low != a.mean.interval.low);
  for (const stats::Estimate& e : {a.mean, a.iqm}) {
    CHECK(e.interval.low < e.value);
    CHECK(e.value < e.interval.high);
  }
  const stats::Aggregate b = stats::aggregate(large, 0.95, 2000, 3);
  CHECK(b.mean.interval.high - b.mean.interval.low < 0.5 * (a.mean.interval.high - a.mean.interval.low));
  // A wider confidence gives a wider interval.
  const stats::Estimate wide = stats::stratified_bootstrap(small, mean_of, 0.99, 2000, 3);
  CHECK(wide.interval.low < a.mean.interval.low);
  CHECK(wide.interval.high > a.mean.interval.high);
}

TEST_CASE("the 95 % interval of the mean covers the true mean about 95 % of the time", "[stats]") {
  decpomdp::Rng rng(2024);
  int covered = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    stats::ScoreTable t(1);
    for (int r = 0; r < 30; ++r) t[0].push_back(2.0 + rng.normal());
    const stats::Estimate e = stats::stratified_bootstrap(t, mean_of, 0.95, 1000, static_cast<std::uint64_t>(trial));
    covered += e.interval.low <= 2.0 && 2.0 <= e.interval.high ? 1 : 0;
  }
  // The percentile bootstrap undercovers a little at n = 30; a broken interval (too narrow,
  // off-centre) falls far outside this band.
  CHECK(covered >= 170);
  CHECK(covered <= 198);
}

TEST_CASE("bad bootstrap input is an error", "[stats]") {
  CHECK_THROWS_AS(stats::stratified_bootstrap({}, mean_of), std::invalid_argument);
  CHECK_THROWS_AS(stats::stratified_bootstrap({{1.0}, {}}, mean_of), std::invalid_argument);
  CHECK_THROWS_AS(stats::stratified_bootstrap({{1.0}}, mean_of, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(stats::stratified_bootstrap({{1.0}}, mean_of, 0.95, 0), std::invalid_argument);
}
