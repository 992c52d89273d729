// What a robot knows (spec section 7): its observation, its knowledge mask and its plan
// stay the same when what it cannot know changes, and change when what it knows does.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "scenario.hpp"

using namespace scenario;
using sm::Cell;
using sm::Pose;

namespace {

// Everything a robot's policy reads: the observations, the mask rows and the plans.
struct Inputs {
  std::vector<float> observations;
  std::vector<std::uint8_t> mask;
  std::vector<int> plans;
  friend bool operator==(const Inputs&, const Inputs&) = default;
};

Inputs inputs(const Scenario& w) {
  Inputs in{w.observations(), std::vector<std::uint8_t>(w.world().num_agents() * w.world().max_action_count()), {}};
  w.world().action_mask(in.mask);
  for (std::size_t r = 0; r < w.world().num_agents(); ++r) {
    in.plans.push_back(w.world().observation_model().planned_action(w.state(), r).value_or(-1));
  }
  return in;
}

// The plans: 0 each robot's own, 1 giving way, 2 giving and making way.
Options honest(int plans = 0) {
  Options o;
  o.mask = sm::MaskMode::knowledge;
  o.next_step = true;
  o.share_shapes = true;
  o.give_way = plans >= 1;
  o.make_way = plans >= 2;
  return o;
}

// Robot 0, an O at (0, 0), sees x, y in -2..3; robot 1, an I at (0, 8), sees x in -1..4 and
// y in 6..11. The rest of the 14 x 14 map is unseen at the start.
const std::vector<Pose> team{{{0, 0}, shape_o}, {{0, 8}, shape_i}};

std::vector<std::string> with_unseen_walls() {
  auto rows = open_map(14, 14);
  for (const Cell c : {Cell{4, 0}, Cell{9, 9}, Cell{12, 3}, Cell{10, 13}, Cell{7, 5}}) {
    rows[static_cast<std::size_t>(c.y)][static_cast<std::size_t>(c.x)] = '@';
  }
  return rows;
}

}  // namespace

TEST_CASE("A robot's inputs do not change with cells the team has not seen", "[smorphi][knowledge]") {
  const int plans = GENERATE(0, 1, 2);
  Scenario open(open_map(14, 14), team, {}, honest(plans));
  Scenario walled(with_unseen_walls(), team, {}, honest(plans));
  REQUIRE(inputs(open) == inputs(walled));
  // The steps reveal cells that hold no difference; inputs stay equal step by step.
  for (const std::vector<int>& actions : {std::vector<int>{down, up}, {down, right}, {down, up}, {down, right}}) {
    open.step(actions);
    walled.step(actions);
    REQUIRE(open.legal(0) == walled.legal(0));
    CHECK(inputs(open) == inputs(walled));
  }
}

TEST_CASE("A robot's inputs do not change with dynamic obstacles outside every window", "[smorphi][knowledge]") {
  const int plans = GENERATE(0, 1, 2);
  Scenario a(open_map(14, 14), team, {{11, 11}}, honest(plans));
  Scenario b(open_map(14, 14), team, {{8, 2}}, honest(plans));
  CHECK(inputs(a) == inputs(b));
  // One that robot 0 sees is in its observation and its mask (it blocks moving right).
  Scenario seen(open_map(14, 14), team, {{2, 0}}, honest());
  CHECK_FALSE(inputs(a) == inputs(seen));
  std::vector<std::uint8_t> mask(2 * 5);
  seen.world().action_mask(mask);
  CHECK(mask[right] == 0);
}

TEST_CASE("The knowledge mask allows an unseen obstacle, the rules reject it, the oracle mask knows it",
          "[smorphi][knowledge]") {
  // The O's reconfiguration workspace holds (4, 0), outside its window and unseen.
  Scenario known(with_unseen_walls(), team, {}, honest());
  std::vector<std::uint8_t> mask(2 * 5);
  known.world().action_mask(mask);
  CHECK(mask[reconfigure] == 1);
  known.step({reconfigure, up});
  CHECK_FALSE(known.legal(0));
  CHECK(known.reward(0) == -2.0);

  Options oracle;
  oracle.mask = sm::MaskMode::oracle;
  Scenario truth(with_unseen_walls(), team, {}, oracle);
  truth.world().action_mask(mask);
  CHECK(mask[reconfigure] == 0);
}

TEST_CASE("The knowledge mask forbids what the robot knows fails", "[smorphi][knowledge]") {
  auto rows = open_map(10, 10);
  rows[0][2] = '@';  // seen: blocks moving right
  Options o = honest();
  Scenario w(rows, {{{0, 0}, shape_o}}, {}, o);
  std::vector<std::uint8_t> mask(5);
  w.world().action_mask(mask);
  // up and left leave the map, right meets the wall, the workspace holds it too.
  CHECK(mask == std::vector<std::uint8_t>{0, 1, 0, 0, 0});
  // A fixed-shape robot never may reconfigure.
  o.robot_options = {sm::RobotOptions{"O"}};
  Scenario fixed(open_map(10, 10), {{{4, 4}, shape_o}}, {}, o);
  fixed.world().action_mask(mask);
  CHECK(mask == std::vector<std::uint8_t>{1, 1, 1, 1, 0});
}

TEST_CASE("Other robots' shapes count only when they are shared", "[smorphi][knowledge]") {
  // With a 2-cell window robot 0 (an O at (2, 2)) sees only itself. Robot 1 at (6, 1): as an
  // O it holds (6, 2), a cell of robot 0's O -> I workspace; as an I it holds (6..9, 1), none.
  // Its anchor is shared either way, its shape only with the option.
  const auto mask_of_robot_0 = [](std::size_t other_shape, bool share, sm::MaskMode mode) {
    Options o;
    o.window = 2;
    o.mask = mode;
    o.share_shapes = share;
    Scenario w(open_map(12, 8), {{{2, 2}, shape_o}, {{6, 1}, other_shape}}, {}, o);
    std::vector<std::uint8_t> mask(2 * 5);
    w.world().action_mask(mask);
    return mask[reconfigure];
  };
  CHECK(mask_of_robot_0(shape_o, false, sm::MaskMode::knowledge) == 1);
  CHECK(mask_of_robot_0(shape_i, false, sm::MaskMode::knowledge) == 1);
  CHECK(mask_of_robot_0(shape_o, true, sm::MaskMode::knowledge) == 0);
  CHECK(mask_of_robot_0(shape_i, true, sm::MaskMode::knowledge) == 1);
  CHECK(mask_of_robot_0(shape_o, false, sm::MaskMode::oracle) == 0);
}

TEST_CASE("Shared shapes are in the observation", "[smorphi][knowledge]") {
  Options o;
  o.share_shapes = true;
  Scenario w(open_map(14, 14), {{{0, 0}, shape_o}, {{0, 8}, shape_i}, {{8, 8}, shape_o}}, {}, o);
  const sm::ObservationLayout l = w.world().observation_model().observation_layout(w.state());
  REQUIRE(l.nearest == l.shapes + 2 * 2);
  const auto o1 = w.observation(1);  // robot 1 sees robot 0 (O) then robot 2 (O)
  CHECK(std::vector<float>(o1.begin() + static_cast<std::ptrdiff_t>(l.shapes),
                           o1.begin() + static_cast<std::ptrdiff_t>(l.nearest)) == std::vector<float>{1, 0, 1, 0});
  const auto o2 = w.observation(2);  // robot 2 sees robot 0 (O) then robot 1 (I)
  CHECK(std::vector<float>(o2.begin() + static_cast<std::ptrdiff_t>(l.shapes),
                           o2.begin() + static_cast<std::ptrdiff_t>(l.nearest)) == std::vector<float>{1, 0, 0, 1});
}
