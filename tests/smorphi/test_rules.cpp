// The rules of the Smorphi world, one test per rule, from hand-built scenarios with the
// exact positions, legality and rewards the rules give.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/env.hpp>
#include <decpomdp/smorphi/generator.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "scenario.hpp"

using namespace scenario;
using sm::Cell;
using sm::Pose;

namespace {

const std::vector<Cell> spec_workspace{{2, 0}, {3, 0}, {4, 0}, {0, 1}, {1, 1}, {2, 1}, {3, 1},
                                       {4, 1}, {0, 2}, {1, 2}, {2, 2}, {3, 2}, {1, 3}, {2, 3}};

std::vector<Cell> translated(const std::vector<Cell>& cells, Cell by) {
  std::vector<Cell> out;
  for (const Cell c : cells) out.push_back(c + by);
  return out;
}

std::vector<Cell> footprint(std::size_t shape, Cell anchor) {
  return translated(sm::ShapeSet::smorphi().shape(shape).footprint, anchor);
}

bool contains(const std::vector<Cell>& cells, Cell c) { return std::find(cells.begin(), cells.end(), c) != cells.end(); }

// A 1-row corridor: only the I shape fits, so one robot covers one new cell per step, and
// every cell is narrow (no O placement covers it): each new cell earns 30.
constexpr double corridor_step = 30.0 + 3 * -0.5;
std::vector<std::string> corridor(int length) { return {std::string(static_cast<std::size_t>(length), '.')}; }

}  // namespace

TEST_CASE("O and I footprints and the reconfiguration workspace are the spec's", "[smorphi][rules]") {
  const sm::ShapeSet s = sm::ShapeSet::smorphi();
  REQUIRE(s.size() == 2);
  CHECK(s.shape(shape_o).name == "O");
  CHECK(s.shape(shape_i).name == "I");
  CHECK(s.shape(shape_o).footprint == std::vector<Cell>{{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  CHECK(s.shape(shape_i).footprint == std::vector<Cell>{{0, 0}, {1, 0}, {2, 0}, {3, 0}});
  REQUIRE(s.transitions().size() == 2);
  for (const sm::Transition& t : s.transitions()) {
    CHECK(t.workspace == spec_workspace);
    CHECK(t.hinge == Cell{2, 1});
    CHECK(t.moving == std::vector<std::size_t>{2, 3});
    CHECK(t.anchor_shift == Cell{0, 0});
  }
  CHECK(s.transitions()[0].from == shape_o);
  CHECK(s.transitions()[0].to == shape_i);
  // The spec's workspace is exactly what M3 and M4 sweep turning 180 degrees about the
  // hinge on the side away from M1 and M2.
  CHECK(sm::swept_cells({{1, 1}, {0, 1}}, {2, 1}, -2) == spec_workspace);
  Scenario w(open_map(8, 8), {{{0, 0}, shape_o}});
  CHECK(w.world().action_count(0) == 5);
}

TEST_CASE("A move translates the footprint by one cell and a move off the map or into a wall is illegal",
          "[smorphi][rules]") {
  auto rows = open_map(8, 8);
  rows[0][4] = '@';
  Scenario w(rows, {{{1, 1}, shape_o}});
  CHECK(w.cells(0) == footprint(shape_o, {1, 1}));

  w.step({up});  // M1 and M2 enter new cells, M3 and M4 the ones M1 and M2 left
  CHECK(w.legal(0));
  CHECK(w.pose(0) == Pose{{1, 0}, shape_o});
  CHECK(w.cells(0) == footprint(shape_o, {1, 0}));
  CHECK(w.reward(0) == 2 * 10.0 + 2 * -0.5);

  w.step({up});  // off the map
  CHECK_FALSE(w.legal(0));
  CHECK(w.pose(0) == Pose{{1, 0}, shape_o});
  CHECK(w.reward(0) == -2.0);

  w.step({left});
  CHECK(w.pose(0) == Pose{{0, 0}, shape_o});
  CHECK(w.reward(0) == 19.0);
  w.step({left});
  CHECK_FALSE(w.legal(0));

  w.step({right});  // back onto covered cells only: 4 revisits
  CHECK(w.pose(0) == Pose{{1, 0}, shape_o});
  CHECK(w.reward(0) == 4 * -0.5);
  w.step({right});
  CHECK(w.pose(0) == Pose{{2, 0}, shape_o});
  w.step({right});  // (4, 0) is a wall
  CHECK_FALSE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 0}, shape_o});
  CHECK(w.state().illegal_moves == 3);

  w.step({down});  // (2, 2) was covered at the reset: one new cell
  CHECK(w.pose(0) == Pose{{2, 1}, shape_o});
  CHECK(w.reward(0) == 10.0 + 3 * -0.5);
}

TEST_CASE("Reconfiguration keeps M1 and M2 and swings M3 and M4 to the other shape", "[smorphi][rules]") {
  Scenario w(open_map(10, 10), {{{2, 2}, shape_o}});
  w.step({reconfigure});
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 2}, shape_i});
  CHECK(w.cells(0) == std::vector<Cell>{{2, 2}, {3, 2}, {4, 2}, {5, 2}});
  // M3 and M4 enter new cells; M1 and M2 did not move, so they earn nothing.
  CHECK(w.reward(0) == 2 * 10.0);
  CHECK(w.state().reconfigurations == 1);
  w.step({reconfigure});
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 2}, shape_o});
  CHECK(w.reward(0) == 2 * -0.5);
}

TEST_CASE("The reconfiguration workspace must be free of static obstacles cell by cell", "[smorphi][rules]") {
  const Cell anchor{2, 2};
  const auto o_cells = footprint(shape_o, {0, 0});
  const auto i_cells = footprint(shape_i, {0, 0});
  for (const Cell ws : spec_workspace) {
    auto rows = open_map(10, 10);
    const Cell wall = anchor + ws;
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
    for (const std::size_t shape : {shape_o, shape_i}) {
      const auto& own = shape == shape_o ? o_cells : i_cells;
      if (contains(own, ws)) continue;  // the robot cannot stand there in that shape
      Scenario w(rows, {{anchor, shape}});
      w.step({reconfigure});
      INFO("wall at workspace cell (" << ws.x << ", " << ws.y << "), shape " << shape);
      CHECK_FALSE(w.legal(0));
      CHECK(w.pose(0) == Pose{anchor, shape});
      CHECK(w.reward(0) == -2.0);
    }
  }
  // Walls next to the workspace but outside it do not matter.
  for (const Cell outside : {Cell{-1, 0}, Cell{-1, 1}, Cell{5, 0}, Cell{5, 1}, Cell{4, 2}, Cell{0, 3}, Cell{3, 3},
                             Cell{0, -1}, Cell{4, -1}, Cell{2, 4}, Cell{-1, 2}}) {
    auto rows = open_map(10, 10);
    const Cell wall = anchor + outside;
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
    for (const std::size_t shape : {shape_o, shape_i}) {
      Scenario w(rows, {{anchor, shape}});
      w.step({reconfigure});
      INFO("wall at (" << outside.x << ", " << outside.y << ") next to the workspace, shape " << shape);
      CHECK(w.legal(0));
    }
  }
}

TEST_CASE("The reconfiguration workspace must lie on the map", "[smorphi][rules]") {
  // At anchor (0, 0) the workspace reaches x = 4 and y = 3.
  Scenario fits(open_map(5, 4), {{{0, 0}, shape_o}});
  fits.step({reconfigure});
  CHECK(fits.legal(0));
  Scenario narrow(open_map(4, 4), {{{0, 0}, shape_o}});
  narrow.step({reconfigure});
  CHECK_FALSE(narrow.legal(0));
  Scenario low(open_map(5, 3), {{{0, 0}, shape_o}});
  low.step({reconfigure});
  CHECK_FALSE(low.legal(0));
  CHECK(low.pose(0) == Pose{{0, 0}, shape_o});
}

TEST_CASE("A dynamic obstacle or another robot in the workspace makes a reconfiguration illegal",
          "[smorphi][rules]") {
  SECTION("a dynamic obstacle") {
    Scenario w(open_map(10, 10), {{{0, 0}, shape_o}}, {{1, 3}});
    w.step({reconfigure});
    CHECK_FALSE(w.legal(0));
  }
  SECTION("another robot's current cells, even if it moves away this step") {
    Scenario w(open_map(10, 10), {{{0, 0}, shape_o}, {{4, 0}, shape_o}});
    w.step({reconfigure, right});
    CHECK_FALSE(w.legal(0));
    CHECK(w.legal(1));
    CHECK(w.pose(0) == Pose{{0, 0}, shape_o});
    CHECK(w.pose(1) == Pose{{5, 0}, shape_o});
  }
  SECTION("another robot's accepted new cells") {
    Scenario w(open_map(10, 10), {{{0, 0}, shape_o}, {{5, 0}, shape_o}});
    w.step({reconfigure, left});  // the second robot moves onto (4, 0) and (4, 1)
    CHECK_FALSE(w.legal(0));
    CHECK(w.legal(1));
    CHECK(w.pose(0) == Pose{{0, 0}, shape_o});
    CHECK(w.pose(1) == Pose{{4, 0}, shape_o});
    CHECK(w.reward(0) == -2.0);
  }
  SECTION("robots next to the workspace do not matter") {
    Scenario w(open_map(10, 10), {{{0, 0}, shape_o}, {{5, 0}, shape_o}});
    w.step({reconfigure, right});
    CHECK(w.legal(0));
    CHECK(w.legal(1));
    CHECK(w.pose(0) == Pose{{0, 0}, shape_i});
  }
}

TEST_CASE("A move onto a dynamic obstacle is illegal", "[smorphi][rules]") {
  Scenario w(open_map(8, 8), {{{0, 0}, shape_o}}, {{2, 1}});
  w.step({right});
  CHECK_FALSE(w.legal(0));
  CHECK(w.pose(0) == Pose{{0, 0}, shape_o});
  CHECK(w.reward(0) <= -2.0);  // the obstacle is next to it as well, unless it walked off
}

TEST_CASE("Robots whose proposals overlap are all rejected", "[smorphi][rules][conflicts]") {
  SECTION("head on") {
    Scenario w(open_map(10, 6), {{{0, 0}, shape_o}, {{3, 0}, shape_o}});
    w.step({right, left});
    CHECK_FALSE(w.legal(0));
    CHECK_FALSE(w.legal(1));
    CHECK(w.pose(0) == Pose{{0, 0}, shape_o});
    CHECK(w.pose(1) == Pose{{3, 0}, shape_o});
    CHECK(w.reward(0) == -2.0);
    CHECK(w.reward(1) == -2.0);
  }
  SECTION("from two sides into one cell") {
    Scenario w(open_map(10, 6), {{{0, 0}, shape_o}, {{2, 2}, shape_o}});
    w.step({right, up});  // both want (2, 1)
    CHECK_FALSE(w.legal(0));
    CHECK_FALSE(w.legal(1));
  }
  SECTION("a robot may follow another into the cells it leaves") {
    Scenario w(open_map(10, 6), {{{0, 0}, shape_o}, {{2, 0}, shape_o}});
    w.step({right, right});
    CHECK(w.legal(0));
    CHECK(w.legal(1));
    CHECK(w.pose(0) == Pose{{1, 0}, shape_o});
    CHECK(w.pose(1) == Pose{{3, 0}, shape_o});
    // The follower's M2 and M3 enter cells the leader covered at the reset.
    CHECK(w.reward(0) == 2 * -0.5 + 2 * -0.5);
  }
}

TEST_CASE("Rejections propagate in rounds along a chain of followers, independently of robot order",
          "[smorphi][rules][conflicts]") {
  // Three O robots in a row; a wall stops the front one.
  const std::vector<Pose> start{{{4, 0}, shape_o}, {{6, 0}, shape_o}, {{8, 0}, shape_o}};
  auto walled = open_map(12, 6);
  walled[0][10] = '@';
  SECTION("the front robot is blocked") {
    Scenario w(walled, start);
    w.step({right, right, right});
    for (std::size_t r = 0; r < 3; ++r) {
      CHECK_FALSE(w.legal(r));
      CHECK(w.pose(r) == start[r]);
    }
  }
  SECTION("the same robots in reverse index order") {
    Scenario w(walled, {start[2], start[1], start[0]});
    w.step({right, right, right});
    for (std::size_t r = 0; r < 3; ++r) CHECK_FALSE(w.legal(r));
  }
  SECTION("without the wall all three move") {
    Scenario w(open_map(12, 6), start);
    w.step({right, right, right});
    CHECK(w.legal(0));
    CHECK(w.legal(1));
    CHECK(w.legal(2));
    CHECK(w.pose(0) == Pose{{5, 0}, shape_o});
    CHECK(w.pose(1) == Pose{{7, 0}, shape_o});
    CHECK(w.pose(2) == Pose{{9, 0}, shape_o});
  }
  SECTION("a robot stepping into the cells the front robot enters stops the chain behind it") {
    Scenario w(open_map(12, 6), start);
    w.step({right, right, down});  // the middle robot's (8, 1) is the front robot's new cell
    CHECK_FALSE(w.legal(0));
    CHECK_FALSE(w.legal(1));
    CHECK_FALSE(w.legal(2));
  }
  SECTION("a rejected robot blocks whoever moves onto its cells") {
    Scenario w(open_map(10, 6), {{{0, 0}, shape_o}, {{2, 0}, shape_o}});
    w.step({right, up});
    CHECK_FALSE(w.legal(0));
    CHECK_FALSE(w.legal(1));
  }
}

TEST_CASE("An uncovered narrow cell earns 30 instead of 10", "[smorphi][rules][rewards]") {
  // Row 4, x 0..3, lies under a wall: no O placement covers it, only an I.
  const std::vector<std::string> rows{"........", "........", "........", "@@@@....", "........"};
  Scenario w(rows, {{{4, 4}, shape_i}});
  std::set<std::pair<int, int>> narrow;
  for (std::size_t i = 0; i < w.map().cells(); ++i) {
    if (w.map().narrow(i)) narrow.insert({w.map().grid().cell(i).x, w.map().grid().cell(i).y});
  }
  CHECK(narrow == std::set<std::pair<int, int>>{{0, 4}, {1, 4}, {2, 4}, {3, 4}});
  CHECK(w.map().coverable_count() == 36);
  for (int x = 3; x >= 0; --x) {
    w.step({left});
    CHECK(w.pose(0) == Pose{{x, 4}, shape_i});
    CHECK(w.reward(0) == 30.0 + 3 * -0.5);
  }
  w.step({left});
  CHECK(w.reward(0) == -2.0);
  w.step({right});
  CHECK(w.reward(0) == 4 * -0.5);
}

TEST_CASE("A dynamic obstacle at Chebyshev distance 1 of the footprint costs 0.5", "[smorphi][rules][rewards]") {
  // The obstacle sits in a walled pocket at (5, 5), so it never moves.
  auto rows = open_map(9, 9);
  for (const Cell wall : {Cell{4, 5}, Cell{6, 5}, Cell{5, 4}, Cell{5, 6}}) {
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
  }
  Scenario w(rows, {{{2, 3}, shape_o}}, {{5, 5}});
  w.step({right});  // the footprint's corner (4, 4) is diagonal to the obstacle
  REQUIRE(w.state().dynamic.size() == 1);
  CHECK(w.state().dynamic[0] == static_cast<std::int32_t>(w.map().grid().index({5, 5})));
  CHECK(w.reward(0) == 2 * 10.0 + 2 * -0.5 - 0.5);
  w.step({up});  // distance 2 now
  CHECK(w.reward(0) == 19.0);
  w.step({down});
  CHECK(w.reward(0) == 4 * -0.5 - 0.5);
}

TEST_CASE("Every coverage threshold pays once, when the step reaches it", "[smorphi][rules][rewards]") {
  // 100 coverable cells: coverage in percent is the covered count.
  Scenario w(corridor(100), {{{0, 0}, shape_i}});
  REQUIRE(w.map().coverable_count() == 100);
  const std::set<int> first{25, 50, 60, 70, 80, 90};
  const std::set<int> late{95, 96, 97, 98, 99};
  double milestones = 0.0;
  for (int k = 1; k <= 96; ++k) {
    const auto outcome = w.step({right});
    const int after = 4 + k;
    double expected = corridor_step;
    if (first.count(after) != 0) expected += 40.0;
    if (late.count(after) != 0) expected += 80.0;
    if (after == 100) expected += 200.0 + 200.0;  // full coverage and the time bonus (t = 96 < T0 = 150)
    INFO("step " << k << ", coverage " << after << " %");
    CHECK(w.reward(0) == expected);
    CHECK(outcome.terminated == (after == 100));
    milestones += w.reward(0) - corridor_step;
  }
  CHECK(milestones == 6 * 40.0 + 5 * 80.0 + 200.0 + 200.0);
}

TEST_CASE("One step may cross several thresholds, and coverage at the reset earns nothing", "[smorphi][rules][rewards]") {
  // 7 cells: the reset covers 4 (57 %), then 71 %, 86 %, 100 %.
  Scenario w(corridor(7), {{{0, 0}, shape_i}});
  w.step({right});
  CHECK(w.reward(0) == corridor_step + 2 * 40.0);  // 60 and 70
  w.step({right});
  CHECK(w.reward(0) == corridor_step + 40.0);  // 80
  const auto outcome = w.step({right});
  CHECK(w.reward(0) == corridor_step + 40.0 + 5 * 80.0 + 200.0 + 200.0);  // 90, 95..99, 100, time bonus
  CHECK(outcome.terminated);
  CHECK_FALSE(outcome.truncated);
  CHECK_THROWS_AS(w.step({right}), std::logic_error);
}

TEST_CASE("The time bonus falls in bands of 200 steps after T0", "[smorphi][rules][rewards]") {
  CHECK(sm::TimeBonus{}.t0(1) == 150);
  CHECK(sm::TimeBonus{}.t0(2) == 200);
  CHECK(sm::TimeBonus{}.t0(5) == 350);
  CHECK(sm::default_max_steps(2) == 1000);
  CHECK(sm::default_max_steps(5) == 1150);
  const int t0 = 150;  // one robot
  const std::vector<std::pair<int, double>> bands{{t0 - 1, 200.0}, {t0, 150.0},       {t0 + 199, 150.0},
                                                  {t0 + 200, 100.0}, {t0 + 399, 100.0}, {t0 + 400, 50.0},
                                                  {t0 + 599, 50.0},  {t0 + 600, 0.0}};
  for (const auto& [finish, bonus] : bands) {
    // 8 cells: 4 covered at the reset, 4 steps right finish; illegal moves up wait before.
    Scenario w(corridor(8), {{{0, 0}, shape_i}});
    for (int t = 1; t <= finish - 4; ++t) w.step({up});
    double last = 0.0;
    for (int k = 0; k < 4; ++k) {
      w.step({right});
      last = w.reward(0);
    }
    INFO("full coverage at step " << finish);
    CHECK(w.state().t == finish);
    CHECK(w.state().complete());
    CHECK(last == corridor_step + 40.0 + 5 * 80.0 + 200.0 + bonus);
  }
}

TEST_CASE("The episode is truncated at t_s with -200 for each robot", "[smorphi][rules][rewards]") {
  Options options;
  options.max_steps = 3;
  Scenario w(open_map(6, 6), {{{0, 0}, shape_o}, {{3, 3}, shape_o}}, {}, options);
  CHECK_FALSE(w.step({up, down}).done());
  CHECK_FALSE(w.step({up, down}).done());
  const auto outcome = w.step({up, right});
  CHECK(outcome.truncated);
  CHECK_FALSE(outcome.terminated);
  CHECK(w.reward(0) == -2.0 - 200.0);
  CHECK(w.reward(1) == 10.0 * 2 + -0.5 * 2 - 200.0);
  CHECK_THROWS_AS(w.step({up, up}), std::logic_error);

  SECTION("full coverage on the last step terminates instead") {
    Options last;
    last.max_steps = 3;
    Scenario c(corridor(7), {{{0, 0}, shape_i}}, {}, last);
    c.step({right});
    c.step({right});
    const auto end = c.step({right});
    CHECK(end.terminated);
    CHECK_FALSE(end.truncated);
    CHECK(c.reward(0) > 0.0);
  }
}

TEST_CASE("The defaults: K dynamic obstacles from the free cells and t_s from the team size", "[smorphi][rules]") {
  CHECK(sm::default_dynamic_obstacles(0) == 1);
  CHECK(sm::default_dynamic_obstacles(29) == 1);
  CHECK(sm::default_dynamic_obstacles(89) == 1);
  CHECK(sm::default_dynamic_obstacles(90) == 2);
  CHECK(sm::default_dynamic_obstacles(147) == 2);
  CHECK(sm::default_dynamic_obstacles(350) == 6);
  auto map = std::make_shared<const sm::MapData>(sm::Grid::from_rows(open_map(12, 10)), sm::ShapeSet::smorphi());
  sm::WorldConfig config;
  config.robots = 3;
  const sm::World w = sm::make_world(map, config);
  CHECK(w.world().dynamic.size() == 2);  // 120 / 60
  CHECK(w.world().max_steps == 1050);
}

TEST_CASE("A dynamic obstacle whose every move is blocked stays; one that walks off the map reappears elsewhere",
          "[smorphi][rules][dynamic]") {
  auto rows = open_map(9, 9);
  for (const Cell wall : {Cell{4, 5}, Cell{6, 5}, Cell{5, 4}, Cell{5, 6}}) {
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
  }
  // One obstacle in the pocket, one in the corner (half of its picks leave the map).
  Scenario w(rows, {{{0, 7}, shape_o}}, {{5, 5}, {8, 0}});
  const sm::Grid& grid = w.map().grid();
  int reappeared = 0;
  int stayed = 0;
  for (int t = 0; t < 200; ++t) {
    const std::vector<std::int32_t> before = w.state().dynamic;
    w.step({t % 2 == 0 ? right : left});
    const auto& after = w.state().dynamic;
    CHECK(after[0] == static_cast<std::int32_t>(grid.index({5, 5})));
    const Cell from = grid.cell(static_cast<std::size_t>(before[1]));
    const Cell to = grid.cell(static_cast<std::size_t>(after[1]));
    CHECK(grid.free(to));
    CHECK(after[1] != after[0]);
    for (const Cell c : w.cells(0)) CHECK(c != to);
    const int dist = std::abs(from.x - to.x) + std::abs(from.y - to.y);
    if (dist == 0) ++stayed;
    if (dist > 1) {
      ++reappeared;
      const bool on_edge = from.x == 0 || from.y == 0 || from.x == 8 || from.y == 8;
      CHECK(on_edge);
    }
  }
  CHECK(reappeared > 0);
  CHECK(stayed > 0);
}

TEST_CASE("Coverage counts covered coverable cells, the reset's included; unreachable free cells are not coverable",
          "[smorphi][rules][coverage]") {
  auto rows = open_map(10, 10);
  // A free cell walled in at (6, 6): free but not coverable.
  for (const Cell wall : {Cell{5, 6}, Cell{7, 6}, Cell{6, 5}, Cell{6, 7}}) {
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
  }
  Scenario w(rows, {{{0, 0}, shape_o}});
  const sm::MapReport report = w.map().report();
  CHECK(report.free == 96);
  CHECK(report.coverable == 95);
  CHECK(report.uncoverable == 1);
  CHECK_FALSE(w.map().coverable(w.map().grid().index({6, 6})));
  CHECK(w.state().covered_count == 4);
  CHECK(w.state().coverage() == Approx(100.0 * 4 / 95));
  w.step({right});
  CHECK(w.state().covered_count == 6);
}

TEST_CASE("Robots start in the component with the most coverable cells, without overlap", "[smorphi][rules][coverage]") {
  // A wall splits a 5-wide left part from a 10-wide right part.
  auto rows = open_map(16, 8);
  for (auto& row : rows) row[5] = '@';
  auto map = std::make_shared<const sm::MapData>(sm::Grid::from_rows(rows), sm::ShapeSet::smorphi());
  CHECK(map->coverable_count() == 80);
  CHECK_FALSE(map->coverable(map->grid().index({0, 0})));
  sm::WorldConfig config;
  config.robots = 3;
  config.dynamic_obstacles = 4;
  sm::World world = sm::make_world(map, config);
  std::vector<float> obs(world.num_agents() * world.observation_size());
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    world.reset(seed, obs);
    std::set<std::int32_t> used;
    for (std::size_t r = 0; r < 3; ++r) {
      for (const std::int32_t c : world.world().robot_cells(r)) {
        CHECK(map->grid().cell(static_cast<std::size_t>(c)).x > 5);
        CHECK(used.insert(c).second);
      }
    }
    for (const std::int32_t c : world.world().dynamic) {
      CHECK(map->grid().free(map->grid().cell(static_cast<std::size_t>(c))));
      CHECK(used.insert(c).second);
    }
  }
}

TEST_CASE("A robot fixed in one shape never reconfigures", "[smorphi][rules]") {
  Options options;
  options.robot_options = {sm::RobotOptions{"O"}};
  Scenario w(open_map(10, 10), {{{2, 2}, shape_o}}, {}, options);
  w.step({reconfigure});
  CHECK_FALSE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 2}, shape_o});
  CHECK(w.reward(0) == -2.0);
}

TEST_CASE("The oracle mask clears the actions the first check rejects", "[smorphi][rules]") {
  Options options;
  options.mask = sm::MaskMode::oracle;
  Scenario w(open_map(10, 10), {{{0, 0}, shape_o}, {{3, 0}, shape_o}}, {}, options);
  std::vector<std::uint8_t> mask(2 * 5);
  w.world().action_mask(mask);
  // Robot 0: up and left leave the map, its workspace holds robot 1. Robot 1: up leaves the map.
  CHECK(mask == std::vector<std::uint8_t>{0, 1, 0, 1, 0, 0, 1, 1, 1, 1});
  Options off;
  Scenario u(open_map(10, 10), {{{0, 0}, shape_o}}, {}, off);
  std::vector<std::uint8_t> all(5);
  u.world().action_mask(all);
  CHECK(all == std::vector<std::uint8_t>{1, 1, 1, 1, 1});
}

TEST_CASE("The observation window is centred on the bounding box, the I shape's extra row below",
          "[smorphi][observation]") {
  auto rows = open_map(10, 10);
  rows[1][1] = '@';
  Scenario w(rows, {{{3, 3}, shape_o}, {{3, 7}, shape_i}}, {{7, 1}});
  const sm::MapReconstruction& model = w.world().observation_model();
  CHECK(model.window_origin(w.state(), 0) == Cell{1, 1});
  CHECK(model.window_origin(w.state(), 1) == Cell{2, 5});
  const sm::ObservationLayout l = model.observation_layout(w.state());
  CHECK(l.shape == 6 * 36);
  CHECK(l.positions == 6 * 36 + 2);
  CHECK(l.nearest == 6 * 36 + 2 + 4);
  CHECK(l.size == 6 * 36 + 2 + 4 + 3);
  CHECK(w.world().observation_size() == l.size);

  const auto o = w.observation(0);
  const auto at = [&](sm::WindowCell kind, int wx, int wy) {
    return o[static_cast<std::size_t>(kind) * 36 + static_cast<std::size_t>(wy * 6 + wx)];
  };
  // Every cell is one-hot.
  for (int k = 0; k < 36; ++k) {
    float sum = 0.0f;
    for (int p = 0; p < 6; ++p) sum += o[static_cast<std::size_t>(p * 36 + k)];
    CHECK(sum == 1.0f);
  }
  CHECK(at(sm::WindowCell::obstacle, 0, 0) == 1.0f);  // (1, 1) is a wall
  CHECK(at(sm::WindowCell::own, 2, 2) == 1.0f);       // the anchor (3, 3)
  CHECK(at(sm::WindowCell::own, 3, 3) == 1.0f);
  CHECK(at(sm::WindowCell::uncovered, 4, 4) == 1.0f);
  CHECK(at(sm::WindowCell::other_robot, 2, 5) == 0.0f);  // (3, 6): free; robot 1 is on row 7
  CHECK(at(sm::WindowCell::uncovered, 2, 5) == 1.0f);
  CHECK(o[l.shape + shape_o] == 1.0f);
  CHECK(o[l.shape + shape_i] == 0.0f);
  CHECK(o[l.positions + 0] == Approx(0.3f));
  CHECK(o[l.positions + 1] == Approx(0.3f));
  CHECK(o[l.positions + 2] == Approx(0.3f));
  CHECK(o[l.positions + 3] == Approx(0.7f));

  const auto o1 = w.observation(1);
  const auto at1 = [&](sm::WindowCell kind, int wx, int wy) {
    return o1[static_cast<std::size_t>(kind) * 36 + static_cast<std::size_t>(wy * 6 + wx)];
  };
  CHECK(at1(sm::WindowCell::own, 1, 2) == 1.0f);  // (3, 7): two rows above the box, three below
  CHECK(at1(sm::WindowCell::own, 4, 2) == 1.0f);
  CHECK(at1(sm::WindowCell::uncovered, 1, 0) == 1.0f);   // (3, 5), just below robot 0
  CHECK(at1(sm::WindowCell::obstacle, 0, 5) == 1.0f);     // row 10 is off the map
  CHECK(o1[l.shape + shape_i] == 1.0f);
  CHECK(o1[l.positions + 0] == Approx(0.3f));  // own first
  CHECK(o1[l.positions + 1] == Approx(0.7f));
}

TEST_CASE("The team-invariant observation holds the nearest robots, relative to the robot, in a fixed length",
          "[smorphi][observation]") {
  Options options;
  options.neighbours = 2;
  options.share_shapes = true;
  // Robot 0 at (2, 2); robot 1 six cells away, robot 2 three, robot 3 seven.
  const std::vector<Pose> team{{{2, 2}, shape_o}, {{8, 2}, shape_i}, {{2, 5}, shape_o}, {{2, 9}, shape_i}};
  Scenario w(open_map(12, 12), team, {}, options);
  const sm::ObservationLayout l = w.world().observation_model().observation_layout(w.state());
  CHECK(l.shapes == l.positions + 2 + 3 * 2);
  CHECK(l.nearest == l.shapes + 2 * 2);
  const auto o = w.observation(0);
  CHECK(o[l.positions] == Approx(2.0f / 12));  // own anchor, absolute
  CHECK(o[l.positions + 1] == Approx(2.0f / 12));
  // Slot 0: robot 2, (0, +3); slot 1: robot 1, (+6, 0); robot 3 is left out.
  CHECK(std::vector<float>(o.begin() + static_cast<std::ptrdiff_t>(l.positions + 2),
                           o.begin() + static_cast<std::ptrdiff_t>(l.shapes)) ==
        std::vector<float>{0.0f, 3.0f / 12, 1.0f, 6.0f / 12, 0.0f, 1.0f});
  CHECK(std::vector<float>(o.begin() + static_cast<std::ptrdiff_t>(l.shapes),
                           o.begin() + static_cast<std::ptrdiff_t>(l.nearest)) ==
        std::vector<float>{1.0f, 0.0f, 0.0f, 1.0f});  // robot 2 is an O, robot 1 an I
  const auto o3 = w.observation(3);  // robot 3 at (2, 9): robot 2 (0, -4), then robot 0 (0, -7)
  CHECK(o3[l.positions + 3] == Approx(-4.0f / 12));
  CHECK(o3[l.positions + 6] == Approx(-7.0f / 12));

  SECTION("the length depends on neither the team nor the map") {
    Scenario pair(open_map(20, 20), {{{2, 2}, shape_o}, {{10, 2}, shape_o}}, {}, options);
    REQUIRE(pair.world().observation_size() == w.world().observation_size());
    const auto p = pair.observation(0);
    CHECK(p[l.positions + 2] == Approx(8.0f / 20));
    CHECK(p[l.positions + 4] == 1.0f);
    for (std::size_t k = l.positions + 5; k < l.positions + 8; ++k) CHECK(p[k] == 0.0f);  // an empty slot
    for (std::size_t k = l.shapes + 2; k < l.nearest; ++k) CHECK(p[k] == 0.0f);
    Scenario alone(open_map(13, 13), {{{2, 2}, shape_o}}, {}, options);
    CHECK(alone.world().observation_size() == w.world().observation_size());
  }
  SECTION("the paper's layout grows with the team") {
    Options paper;
    paper.share_shapes = true;
    Scenario four(open_map(12, 12), team, {}, paper);
    Scenario pair(open_map(12, 12), {team[0], team[1]}, {}, paper);
    CHECK(four.world().observation_size() == pair.world().observation_size() + 2 * (2 + 2));
  }
}

TEST_CASE("The nearest uncovered cell comes from the shared reconstructed map, ties by y then x",
          "[smorphi][observation]") {
  Scenario w(open_map(10, 10), {{{0, 0}, shape_o}});
  const sm::MapReconstruction& model = w.world().observation_model();
  // The first window holds x, y in 0..3. At path length 2 from (0, 0): (2, 0) and (0, 2).
  CHECK(model.known({3, 3}));
  CHECK_FALSE(model.known({4, 0}));
  const auto target = model.nearest_uncovered(w.state(), 0);
  REQUIRE(target.has_value());
  CHECK(*target == Cell{2, 0});
  const auto o = w.observation(0);
  const auto l = model.observation_layout(w.state());
  CHECK(o[l.nearest] == Approx(0.2f));
  CHECK(o[l.nearest + 1] == 0.0f);
  CHECK(o[l.nearest + 2] == 0.0f);

  SECTION("none known: the flag is set") {
    Scenario c(corridor(5), {{{0, 0}, shape_i}});
    c.step({right});  // covers everything
    const auto oc = c.observation(0);
    const auto lc = c.world().observation_model().observation_layout(c.state());
    CHECK(oc[lc.nearest + 2] == 1.0f);
    CHECK(oc[lc.nearest] == 0.0f);
  }
}

// The nearest uncovered cell by a plain breadth-first search over cells, for comparison.
std::optional<Cell> nearest_by_plain_search(const sm::MapReconstruction& model, const sm::WorldState& s, std::size_t r) {
  const sm::Grid& g = s.map->grid();
  const auto passable = [&](Cell c) { return g.in_bounds(c) && !(model.known(c) && g.blocked(g.index(c))); };
  std::vector<int> dist(g.size(), -1);
  std::vector<Cell> queue{s.poses[r].anchor};
  dist[g.index(queue[0])] = 0;
  std::optional<Cell> best;
  int best_dist = -1;
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const Cell c = queue[q];
    const int d = dist[g.index(c)];
    if (best_dist >= 0 && d > best_dist) break;
    if (model.known(c) && !g.blocked(g.index(c)) && !model.known_covered(c)) {
      if (!best || c.y < best->y || (c.y == best->y && c.x < best->x)) best = c;
      best_dist = d;
    }
    for (const Cell m : sm::move_offsets) {
      const Cell n = c + m;
      if (passable(n) && dist[g.index(n)] < 0) {
        dist[g.index(n)] = d + 1;
        queue.push_back(n);
      }
    }
  }
  return best;
}

TEST_CASE("The nearest uncovered cell agrees with a plain search on maps of any width", "[smorphi][observation]") {
  decpomdp::Rng rng{11};
  for (const int width : {13, 63, 64, 65, 130}) {
    for (int trial = 0; trial < 4; ++trial) {
      auto rows = open_map(width, 12);
      for (auto& row : rows) {
        for (char& c : row) c = rng.uniform01() < 0.15 ? '@' : '.';
      }
      const sm::MapData data(sm::Grid::from_rows(rows), sm::ShapeSet::smorphi());
      REQUIRE_FALSE(data.start_placements().empty());
      const auto id = static_cast<std::size_t>(data.start_placements().front());
      Scenario w(rows, {{data.grid().cell(id % data.cells()), id / data.cells()}}, {}, Options{});
      const sm::MapReconstruction& model = w.world().observation_model();
      for (int t = 0; t < 60; ++t) {
        INFO("width " << width << " trial " << trial << " step " << t);
        CHECK(model.nearest_uncovered(w.state(), 0) == nearest_by_plain_search(model, w.state(), 0));
        if (w.state().complete()) break;
        w.step({static_cast<int>(rng.uniform_int(5))});
      }
    }
  }
}

// Test map 13_2: rooms joined by 1-cell slits (I only) and a 2-wide shaft (O only). The
// top-left room's only way out is the slit at (6, 1).
const std::vector<std::string> rooms_13_2{
    "......@......", ".............", "......@......", "......@......", "......@......",
    "@@@@@@@@@@..@", "......@......", "......@......", "..@@..@..@@..", "......@......",
    "......@......", ".............", "......@......"};

TEST_CASE("The next-step option: a robot that follows its planned action covers a map of rooms alone",
          "[smorphi][observation]") {
  // The robot starts as an O in the top-left room: the plan must reconfigure before it can leave.
  Options options;
  options.next_step = true;
  Scenario w(rooms_13_2, {{{0, 0}, shape_o}}, {}, options);
  const sm::MapReconstruction& model = w.world().observation_model();
  const sm::ObservationLayout l = model.observation_layout(w.state());
  REQUIRE(l.next_step == l.nearest + 3);
  REQUIRE(l.size == l.next_step + 5);
  bool reconfigured = false;
  int t = 0;
  for (; t < 1000 && w.state().covered_count < w.map().coverable_count(); ++t) {
    const auto action = model.planned_action(w.state(), 0);
    REQUIRE(action.has_value());
    const auto o = w.observation(0);
    for (int k = 0; k < 5; ++k) CHECK(o[l.next_step + static_cast<std::size_t>(k)] == (k == *action ? 1.0f : 0.0f));
    if (*action == reconfigure && w.pose(0).anchor.x < 6) reconfigured = true;
    w.step({*action});
    // Moves go only to cells next to the robot, which its window always shows, and a
    // reconfiguration only where the workspace is known to be free: nothing is rejected.
    REQUIRE(w.legal(0));
  }
  CHECK(reconfigured);
  CHECK(w.state().covered_count == w.map().coverable_count());
  CHECK(t < 300);
  // Covered: no plan, and the one-hot is all zero.
  CHECK_FALSE(model.planned_action(w.state(), 0).has_value());
  const auto done = w.observation(0);
  CHECK(std::count(done.begin() + static_cast<std::ptrdiff_t>(l.next_step), done.end(), 1.0f) == 0);
}

TEST_CASE("The next-step option: ties go to the lower action, and a fixed robot never reconfigures",
          "[smorphi][observation]") {
  Options options;
  options.next_step = true;
  // An O at (0, 0) of an open map: up and left leave the map, down and right both reach
  // uncovered cells in one move; down has the lower index.
  Scenario open(open_map(10, 10), {{{0, 0}, shape_o}}, {}, options);
  CHECK(open.world().observation_model().planned_action(open.state(), 0) == down);
  // Another robot's cells block: with a robot below, the plan goes right.
  Scenario blocked(open_map(10, 10), {{{0, 0}, shape_o}, {{0, 2}, shape_o}}, {}, options);
  CHECK(blocked.world().observation_model().planned_action(blocked.state(), 0) == right);

  // A fixed O in the top-left room of test map 13_2: its plans cover the room, never
  // reconfigure, and end when only unreachable cells are left.
  options.robot_options = {sm::RobotOptions{"O"}};
  Scenario fixed(rooms_13_2, {{{0, 0}, shape_o}}, {}, options);
  const sm::MapReconstruction& model = fixed.world().observation_model();
  for (int t = 0; t < 100; ++t) {
    const auto action = model.planned_action(fixed.state(), 0);
    if (!action) break;
    REQUIRE(*action < reconfigure);
    fixed.step({*action});
    REQUIRE(fixed.legal(0));
  }
  CHECK_FALSE(model.planned_action(fixed.state(), 0).has_value());
  CHECK(fixed.state().covered_count == 30);  // the room: x 0..5, y 0..4
  CHECK(model.known({7, 1}));                // seen through the slit, out of reach
}

TEST_CASE("The give-way option: two robots no longer both plan into the one cell between them",
          "[smorphi][observation]") {
  // Two I robots in a corridor one cell high, the one uncovered cell (4, 0) between them.
  const std::vector<std::string> corridor{"........."};
  const std::vector<Pose> team{{{0, 0}, shape_i}, {{5, 0}, shape_i}};
  Options options;
  options.next_step = true;
  options.share_shapes = true;
  // Without it both plan into the cell, and the rules refuse both for as long as they follow.
  Scenario plain(corridor, team, {}, options);
  const sm::MapReconstruction& model = plain.world().observation_model();
  for (int t = 0; t < 3; ++t) {
    REQUIRE(model.planned_action(plain.state(), 0) == right);
    REQUIRE(model.planned_action(plain.state(), 1) == left);
    plain.step({right, left});
    CHECK_FALSE(plain.legal(0));
    CHECK_FALSE(plain.legal(1));
  }
  CHECK_FALSE(plain.state().complete());
  // With it robot 1 gives way: the cell robot 0's plan enters counts as held, so robot 1 has
  // no plan left, and robot 0's step is not refused (robot 1 bumps into the map's edge).
  options.give_way = true;
  Scenario yielding(corridor, team, {}, options);
  const sm::MapReconstruction& ordered = yielding.world().observation_model();
  CHECK(ordered.planned_action(yielding.state(), 0) == right);
  CHECK_FALSE(ordered.planned_action(yielding.state(), 1).has_value());
  yielding.step({right, right});
  CHECK(yielding.legal(0));
  CHECK(yielding.state().complete());
}

namespace {
// An action the rules refuse at once (a robot that takes it stays: there is no stay action).
int refused_action(const Scenario& w, std::size_t r) {
  std::array<std::int32_t, sm::max_modules> cells{};
  for (int a = 0; a < 5; ++a) {
    if (!sm::passes_first_check(w.state(), r, w.world().agents()[r].propose(w.pose(r), a), cells)) return a;
  }
  FAIL("robot " << r << " has no refused action");
  return 0;
}

// Steps a scenario with every robot taking its planned action, or a refused one (waiting)
// when it has none, until the map is covered or `steps` have passed; returns the steps taken.
int follow_plans(Scenario& w, int steps) {
  const sm::MapReconstruction& model = w.world().observation_model();
  int t = 0;
  for (; t < steps && !w.state().complete(); ++t) {
    std::vector<int> actions;
    for (std::size_t r = 0; r < w.state().robots(); ++r) {
      const auto planned = model.planned_action(w.state(), r);
      actions.push_back(planned ? *planned : refused_action(w, r));
    }
    w.step(actions);
  }
  return t;
}
}  // namespace

TEST_CASE("The make-way option: two O robots that start in a room whose exit only the I passes cover the map",
          "[smorphi][observation]") {
  // The top-left room of test map 13_2 (x 0..5, y 0..4; its one exit the slit at (6, 1)),
  // two O robots in it. Following plans that only give way (a robot without a plan waits),
  // they stop short of the map: one comes to stand in the other's way, and neither has a
  // plan from then on.
  const std::vector<Pose> team{{{4, 0}, shape_o}, {{4, 2}, shape_o}};
  Options options;
  options.next_step = true;
  options.share_shapes = true;
  options.give_way = true;
  Scenario stuck(rooms_13_2, team, {}, options);
  CHECK(follow_plans(stuck, 400) == 400);
  CHECK_FALSE(stuck.state().complete());
  CHECK_FALSE(stuck.world().observation_model().planned_action(stuck.state(), 0).has_value());
  CHECK_FALSE(stuck.world().observation_model().planned_action(stuck.state(), 1).has_value());
  // Making way, the one in the way steps out of the other's plan: the plans alone cover the
  // whole map.
  options.make_way = true;
  Scenario out(rooms_13_2, team, {}, options);
  CHECK(follow_plans(out, 400) < 400);
  CHECK(out.state().complete());
  // The plans that make way use only what the team knows: with a wall more in the
  // bottom-right room they are the same until a robot sees it.
  std::vector<std::string> walled = rooms_13_2;
  walled[11][11] = '@';
  Scenario a(rooms_13_2, team, {}, options);
  Scenario b(walled, team, {}, options);
  int same = 0;
  for (; !a.world().observation_model().known({11, 11}); ++same) {
    std::vector<int> actions;
    for (std::size_t r = 0; r < 2; ++r) {
      const auto planned = a.world().observation_model().planned_action(a.state(), r);
      REQUIRE(planned == b.world().observation_model().planned_action(b.state(), r));
      actions.push_back(planned ? *planned : refused_action(a, r));
    }
    a.step(actions);
    b.step(actions);
    REQUIRE(a.pose(0) == b.pose(0));
    REQUIRE(a.pose(1) == b.pose(1));
  }
  // The waiting had ended before the wall came into view: a robot had left the room.
  CHECK((a.pose(0).anchor.x >= 6 || a.pose(1).anchor.x >= 6));
  CHECK(same > 10);
}

namespace {
// A view that allows every step, to read where an action leads.
struct AnyView {
  [[nodiscard]] bool fits(std::size_t, Cell) const { return true; }
  [[nodiscard]] bool clear(std::size_t, Cell) const { return true; }
};

// The cells a robot's action enters: its new footprint and, for a reconfiguration, the workspace.
std::set<std::size_t> entered(const sm::WorldState& s, std::size_t robot, int action) {
  const sm::MapData& map = *s.map;
  const Pose& p = s.poses[robot];
  sm::Step step;
  REQUIRE(sm::allowed(map.shapes(), p.shape, p.anchor, action, true, AnyView{}, step));
  std::set<std::size_t> cells;
  for (const Cell f : map.shapes().shape(step.shape).footprint) cells.insert(map.grid().index(step.anchor + f));
  if (step.reconfigures()) {
    for (const Cell w : map.shapes().transitions()[step.transition].workspace) cells.insert(map.grid().index(p.anchor + w));
  }
  return cells;
}
}  // namespace

TEST_CASE("A search of the placement graph leaves the whole plan behind it", "[smorphi][legality]") {
  // The static map alone: an O at (0, 0) in the top-left room of test map 13_2, to cover (7, 1)
  // beyond the slit that only the I passes.
  const sm::MapData map(sm::Grid::from_rows(rooms_13_2), sm::ShapeSet::smorphi());
  struct StaticView {
    const sm::MapData* map;
    [[nodiscard]] bool free(Cell c) const { return map->grid().in_bounds(c) && map->grid().free(c); }
    [[nodiscard]] bool fits(std::size_t shape, Cell anchor) const {
      return std::ranges::all_of(map->shapes().shape(shape).footprint, [&](Cell f) { return free(anchor + f); });
    }
    [[nodiscard]] bool clear(std::size_t t, Cell anchor) const {
      return std::ranges::all_of(map->shapes().transitions()[t].workspace, [&](Cell w) { return free(anchor + w); });
    }
  };
  const StaticView view{&map};
  const auto covers = [&](std::size_t shape, Cell anchor) {
    return std::ranges::any_of(map.shapes().shape(shape).footprint, [&](Cell f) { return anchor + f == Cell{7, 1}; });
  };
  sm::SearchScratch scratch;
  const int first = sm::first_action(map.shapes(), 13, 13, shape_o, {0, 0}, true, view, covers, scratch);
  REQUIRE(first >= 0);
  REQUIRE(scratch.goal >= 0);
  // Walked back from the goal, every step is allowed from the placement before it and leads
  // to the next; the first is the action returned, and the plan reconfigures on the way.
  const std::size_t n = 13 * 13;
  const auto pose = [&](std::int32_t id) {
    return Pose{map.grid().cell(static_cast<std::size_t>(id) % n), static_cast<std::size_t>(id) / n};
  };
  const Pose goal = pose(scratch.goal);
  CHECK(covers(goal.shape, goal.anchor));
  std::vector<int> plan;
  for (std::int32_t v = scratch.goal; v != scratch.start; v = scratch.parent[static_cast<std::size_t>(v)]) {
    const Pose from = pose(scratch.parent[static_cast<std::size_t>(v)]);
    sm::Step step;
    REQUIRE(sm::allowed(map.shapes(), from.shape, from.anchor, scratch.via[static_cast<std::size_t>(v)], true, view, step));
    CHECK(Pose{step.anchor, step.shape} == pose(v));
    plan.insert(plan.begin(), step.action);
  }
  CHECK(pose(scratch.start) == Pose{{0, 0}, shape_o});
  CHECK(plan.front() == first);
  CHECK(std::ranges::count(plan, reconfigure) == 1);
}

TEST_CASE("The give-way option: no two robots' plans enter the same cell, and the first robot plans as alone",
          "[smorphi][observation]") {
  std::size_t pairs = 0;
  for (const std::uint64_t seed : {1U, 2U, 3U}) {
    sm::GeneratorOptions g;
    g.size = 16;
    g.seed = seed;
    auto map = std::make_shared<const sm::MapData>(sm::generate_map(g), sm::ShapeSet::smorphi());
    sm::WorldConfig config;
    config.robots = 4;
    config.next_step = true;
    config.share_shapes = true;
    sm::WorldConfig ordered_config = config;
    ordered_config.give_way = true;
    auto world = sm::make_world(map, ordered_config);
    auto alone = sm::make_world(map, config);
    std::vector<float> observations(world.num_agents() * world.observation_size());
    std::vector<float> rewards(world.num_agents());
    world.reset(seed, observations);
    alone.reset(seed, observations);
    decpomdp::Rng rng{seed};
    for (int t = 0; t < 150 && !world.world().complete(); ++t) {
      INFO("map seed " << seed << " step " << t);
      const sm::WorldState& s = world.world();
      const auto first = world.observation_model().planned_action(s, 0);
      CHECK(first == alone.observation_model().planned_action(alone.world(), 0));
      std::vector<std::set<std::size_t>> before;
      for (std::size_t r = 0; r < s.robots(); ++r) {
        const auto action = world.observation_model().planned_action(s, r);
        if (!action) continue;
        const std::set<std::size_t> mine = entered(s, r, *action);
        for (const auto& other : before) {
          for (const std::size_t c : mine) CHECK(other.count(c) == 0);
          ++pairs;
        }
        before.push_back(mine);
      }
      std::vector<int> actions;
      for (std::size_t r = 0; r < s.robots(); ++r) actions.push_back(static_cast<int>(rng.uniform_int(5)));
      world.step(actions, observations, rewards);
      alone.step(actions, observations, rewards);
    }
  }
  CHECK(pairs > 100);
}

TEST_CASE("The global state holds the reconstructed map, the robots and coverage and time", "[smorphi][observation]") {
  Scenario w(open_map(10, 10), {{{0, 0}, shape_o}, {{6, 6}, shape_i}}, {{9, 0}});
  const std::size_t n = 100;
  REQUIRE(w.world().state_size() == 6 * n + 2 * (2 + 2) + 2);
  std::vector<float> s(w.world().state_size());
  w.world().state(s);
  const auto plane = [&](std::size_t p, Cell c) { return s[p * n + static_cast<std::size_t>(c.y * 10 + c.x)]; };
  CHECK(plane(0, {0, 9}) == 1.0f);  // unknown
  CHECK(plane(3, {0, 0}) == 1.0f);  // known, covered
  CHECK(plane(2, {2, 2}) == 1.0f);  // known, uncovered
  CHECK(plane(4, {1, 1}) == 1.0f);  // a robot module
  CHECK(plane(4, {9, 6}) == 1.0f);
  CHECK(plane(5, {9, 0}) == 1.0f);  // the dynamic obstacle (known or not)
  const std::size_t robots = 6 * n;
  CHECK(s[robots + 0] == 0.0f);
  CHECK(s[robots + 2] == 1.0f);  // O
  CHECK(s[robots + 4] == Approx(0.6f));
  CHECK(s[robots + 5] == Approx(0.6f));
  CHECK(s[robots + 7] == 1.0f);  // I
  CHECK(s[robots + 8] == Approx(8.0f / 100.0f));
  CHECK(s[robots + 9] == 0.0f);
}
