#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <catch2/catch.hpp>

#include <decpomdp/train/curves.hpp>

#include "common.hpp"

namespace train = decpomdp::train;
using testing::fresh_dir;
using testing::read_text;

TEST_CASE("A progress column skips empty cells and names the line of a bad one", "[train][curves]") {
  const auto dir = fresh_dir("curves");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "progress.csv") << "iteration,timesteps,mean_return,eval\n1,100,2.5,\n2,200,,7\n3,300,-1,8\n";
  const train::Curve c = train::progress_column(dir / "progress.csv", "mean_return");
  CHECK(c.x == std::vector<double>{100, 300});
  CHECK(c.y == std::vector<double>{2.5, -1});
  CHECK(train::progress_column(dir / "progress.csv", "eval").x == std::vector<double>{200, 300});
  CHECK_THROWS_WITH(train::progress_column(dir / "progress.csv", "coverage"),
                    Catch::Contains("progress.csv:1: no column 'coverage'"));
  std::ofstream(dir / "bad.csv") << "timesteps,mean_return\n100,1\n200,x1\n";
  CHECK_THROWS_WITH(train::progress_column(dir / "bad.csv", "mean_return"), Catch::Contains("bad.csv:3:"));
  CHECK_THROWS_AS(train::progress_column(dir / "missing.csv", "mean_return"), std::runtime_error);
}

TEST_CASE("Charts draw a line per curve, a band where one has edges, and a legend", "[train][curves]") {
  const auto dir = fresh_dir("charts");
  std::filesystem::create_directories(dir);
  train::Curve banded{"mappo", {0, 1, 2}, {1, 2, 3}, {0.5, 1.5, 2.5}, {1.5, 2.5, 3.5}};
  train::Curve plain{"ippo", {0, 1, 2}, {1, 1, 1}, {}, {}};
  train::write_charts_svg(dir / "c.svg", {{"return", "timesteps", {banded, plain}}, {"single", "steps", {plain}}});
  const std::string svg = read_text(dir / "c.svg");
  CHECK(svg.rfind("<svg ", 0) == 0);
  CHECK(svg.find("width=\"800\"") != std::string::npos);
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto at = svg.find(what); at != std::string::npos; at = svg.find(what, at + 1)) ++n;
    return n;
  };
  CHECK(count("<polygon") == 1);
  CHECK(count("<polyline") == 3);
  // The legend names both curves of the first chart; a single curve needs none.
  CHECK(count(">mappo</text>") == 1);
  CHECK(count(">ippo</text>") == 1);
  CHECK_THROWS_AS(train::write_charts_svg(dir / "no" / "such" / "dir.svg", {}), std::runtime_error);
}
