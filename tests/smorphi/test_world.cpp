// The Smorphi world as a library Environment: the concepts, the parallel API, vectorised
// stepping, seeds, reward re-weighting, and robots with more shapes than O and I.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/concepts.hpp>
#include <decpomdp/env.hpp>
#include <decpomdp/random.hpp>
#include <decpomdp/thread_pool.hpp>
#include <decpomdp/vector_env.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "scenario.hpp"

using namespace scenario;
using sm::Cell;
using sm::Pose;

static_assert(decpomdp::Environment<sm::World>);
static_assert(decpomdp::MaskedEnvironment<sm::World>);
static_assert(decpomdp::ReportsMetrics<sm::World>);
static_assert(decpomdp::Environment<sm::BasicWorld<decltype(sm::table_one().without<sm::NearObstacle>())>>);

namespace {

const std::filesystem::path maps_dir = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps";

std::shared_ptr<const sm::MapData> shipped(const std::string& name) {
  return std::make_shared<const sm::MapData>(sm::load_map(maps_dir / name), sm::ShapeSet::smorphi());
}

struct Recording {
  std::vector<float> observations, states, rewards;
  std::vector<double> returns;
  std::vector<std::uint64_t> lengths;
};

Recording run_vector(std::size_t threads, std::uint64_t seed, bool generated = false) {
  decpomdp::ThreadPool pool{threads};
  const auto map = shipped("train/13_1.map");
  sm::WorldConfig config;
  config.robots = 2;
  config.max_steps = 60;  // short episodes, so several end and restart
  if (generated) config.generate = sm::GeneratorOptions{};
  std::vector<sm::World> worlds;
  for (int e = 0; e < 4; ++e) worlds.push_back(sm::make_world(map, config));
  decpomdp::VectorEnv vec{std::move(worlds), decpomdp::SeedTree{seed}, pool};
  vec.reset();
  decpomdp::Rng rng{seed};
  std::vector<int> actions(4 * 2);
  Recording rec;
  for (int t = 0; t < 200; ++t) {
    for (int& a : actions) a = static_cast<int>(rng.uniform_int(5));
    vec.step(actions);
    rec.observations.insert(rec.observations.end(), vec.observations().begin(), vec.observations().end());
    rec.states.insert(rec.states.end(), vec.states().begin(), vec.states().end());
    rec.rewards.insert(rec.rewards.end(), vec.rewards().begin(), vec.rewards().end());
    for (std::size_t e = 0; e < 4; ++e) {
      if (vec.outcomes()[e].done()) {
        rec.returns.push_back(vec.episode(e).total_return);
        rec.lengths.push_back(vec.episode(e).length);
      }
    }
  }
  return rec;
}

}  // namespace

TEST_CASE("The world's sizes: 5 actions, the documented observation and state lengths", "[smorphi][world]") {
  const auto map = shipped("train/16_1.map");
  sm::WorldConfig config;
  config.robots = 3;
  const sm::World w = sm::make_world(map, config);
  CHECK(w.num_agents() == 3);
  for (std::size_t r = 0; r < 3; ++r) CHECK(w.action_count(r) == 5);
  CHECK(w.observation_size() == 6 * 36 + 2 + 2 * 3 + 3);
  CHECK(w.state_size() == 6 * 16 * 16 + 3 * (2 + 2) + 2);
  CHECK(w.world().dynamic.size() == sm::default_dynamic_obstacles(map->free_count()));
  CHECK(w.world().max_steps == 1050);
  sm::WorldConfig wide = config;
  wide.window = 8;
  CHECK(sm::make_world(map, wide).observation_size() == 6 * 64 + 2 + 2 * 3 + 3);
}

TEST_CASE("The parallel API: the same seed and actions give the same episode", "[smorphi][world]") {
  const auto map = shipped("train/13_2.map");
  sm::WorldConfig config;
  const auto play = [&](std::uint64_t seed) {
    decpomdp::ParallelEnv env{sm::make_world(map, config)};
    std::vector<float> all;
    const auto& first = env.reset(seed);
    all.insert(all.end(), first.observations.begin(), first.observations.end());
    decpomdp::Rng rng{11};
    std::vector<int> actions(2);
    for (int t = 0; t < 300; ++t) {
      for (int& a : actions) a = static_cast<int>(rng.uniform_int(5));
      const auto& r = env.step(actions);
      all.insert(all.end(), r.observations.begin(), r.observations.end());
      all.insert(all.end(), r.rewards.begin(), r.rewards.end());
      const auto s = env.state();
      all.insert(all.end(), s.begin(), s.end());
      REQUIRE(r.info.size() == 4);
      CHECK(r.info[0].name == "coverage");
      if (r.terminated || r.truncated) break;
    }
    return all;
  };
  CHECK(play(5) == play(5));
  CHECK(play(5) != play(6));
}

TEST_CASE("VectorEnv over Smorphi worlds gives identical results for 1 and 2 threads", "[smorphi][world]") {
  const bool generated = GENERATE(false, true);
  INFO("generated maps: " << generated);
  const Recording one = run_vector(1, 21, generated);
  const Recording two = run_vector(2, 21, generated);
  CHECK(one.observations == two.observations);
  CHECK(one.states == two.states);
  CHECK(one.rewards == two.rewards);
  CHECK(one.returns == two.returns);
  CHECK(one.lengths == two.lengths);
  CHECK(one.returns.size() >= 8);
}

TEST_CASE("Generated-map worlds draw a fresh map every episode from its seed", "[smorphi][world]") {
  const auto base = shipped("validation/13_1.map");
  sm::WorldConfig config;
  config.generate = sm::GeneratorOptions{};  // 13 x 13 maps of the training kind
  sm::World a = sm::make_world(base, config);
  sm::World b = sm::make_world(base, config);
  std::vector<float> obs(a.num_agents() * a.observation_size());
  a.reset(5, obs);
  b.reset(5, obs);
  const sm::Grid first = a.world().map->grid();
  CHECK(b.world().map->grid() == first);  // the same seed, the same map
  CHECK_FALSE(first == base->grid());
  CHECK(sm::meets_requirements(a.world().map->report(), sm::GeneratorOptions{}));
  CHECK(a.world().dynamic.size() == sm::default_dynamic_obstacles(a.world().map->free_count()));
  a.reset(6, obs);
  CHECK_FALSE(a.world().map->grid() == first);
  // Observation and state sizes stay those of the size; the episode plays to its end.
  CHECK(a.observation_size() == 6 * 36 + 2 + 4 + 3);
  std::vector<float> rewards(2);
  decpomdp::Rng rng{3};
  std::vector<int> actions(2);
  for (int t = 0; t < 2000 && !a.dynamics().outcome(a.world()).done(); ++t) {
    for (int& x : actions) x = static_cast<int>(rng.uniform_int(5));
    a.step(actions, obs, rewards);
  }
  CHECK(a.dynamics().outcome(a.world()).done());
  config.generate->size = 16;
  CHECK_THROWS_WITH(sm::make_world(base, config), Catch::Contains("generated maps of size 16"));
}

TEST_CASE("A Table I term can be dropped or re-weighted by type", "[smorphi][world][rewards]") {
  // The obstacle sits in a walled pocket next to the path, so it never moves.
  auto rows = open_map(9, 9);
  for (const Cell wall : {Cell{4, 5}, Cell{6, 5}, Cell{5, 4}, Cell{5, 6}}) {
    rows[static_cast<std::size_t>(wall.y)][static_cast<std::size_t>(wall.x)] = '@';
  }
  auto map = std::make_shared<const sm::MapData>(sm::Grid::from_rows(rows), sm::ShapeSet::smorphi());
  sm::WorldConfig config;
  config.robots = 1;
  config.start = sm::StartState{{{{2, 3}, shape_o}}, {{5, 5}}};
  const auto first_reward = [&](auto reward) {
    auto world = sm::make_world(map, config, reward);
    std::vector<float> obs(world.observation_size());
    std::vector<float> rewards(1);
    world.reset(0, obs);
    world.step(std::vector<int>{right}, obs, rewards);
    return static_cast<double>(rewards[0]);
  };
  CHECK(first_reward(sm::table_one()) == 18.5);
  CHECK(first_reward(sm::table_one().without<sm::NearObstacle>()) == 19.0);
  CHECK(first_reward(sm::table_one().reweighted<sm::NewCell>(2.0)) == 38.5);
  CHECK(first_reward(sm::table_one().replaced(sm::Revisit{-1.0})) == 17.5);
  CHECK(sm::table_one().names().size() == 10);
}

TEST_CASE("Bad world settings are refused with a clear message", "[smorphi][world]") {
  const auto map = shipped("train/13_1.map");
  sm::WorldConfig config;
  config.robots = 0;
  CHECK_THROWS_AS(sm::make_world(map, config), std::invalid_argument);
  config.robots = 2;
  config.robot_options = {sm::RobotOptions{"O"}};
  CHECK_THROWS_WITH(sm::make_world(map, config), Catch::Contains("1 robot settings for 2 robots"));
  config.robot_options = {sm::RobotOptions{"O"}, sm::RobotOptions{"X"}};
  CHECK_THROWS_WITH(sm::make_world(map, config), Catch::Contains("unknown fixed shape 'X'"));
  config.robot_options.clear();
  config.dynamic_obstacles = 1000;
  CHECK_THROWS_AS(sm::make_world(map, config), std::invalid_argument);
  config.dynamic_obstacles.reset();
  config.window = 0;
  CHECK_THROWS_AS(sm::make_world(map, config), std::invalid_argument);
  config.window = 6;
  config.start = sm::StartState{{{{0, 0}, shape_o}, {{0, 0}, shape_o}}, {}};
  CHECK_THROWS_WITH(sm::make_world(map, config), Catch::Contains("overlaps another robot"));
  config.start = sm::StartState{{{{6, 0}, shape_o}, {{0, 0}, shape_o}}, {}};
  CHECK_THROWS_WITH(sm::make_world(map, config), Catch::Contains("not a legal placement"));
  sm::World w = sm::make_world(map, sm::WorldConfig{});
  std::vector<float> obs(2 * w.observation_size());
  std::vector<float> rewards(2);
  w.reset(0, obs);
  CHECK_THROWS_AS(w.step(std::vector<int>{0, 5}, obs, rewards), std::out_of_range);
}

TEST_CASE("Fixed-shape robots keep their shape all episode", "[smorphi][world]") {
  const auto map = shipped("compare/13_1.map");
  sm::WorldConfig config;
  config.robot_options = {sm::RobotOptions{"I"}, sm::RobotOptions{"O"}};
  sm::World w = sm::make_world(map, config);
  std::vector<float> obs(2 * w.observation_size());
  std::vector<float> rewards(2);
  decpomdp::Rng rng{3};
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    w.reset(seed, obs);
    for (int t = 0; t < 200; ++t) {
      CHECK(w.world().poses[0].shape == shape_i);
      CHECK(w.world().poses[1].shape == shape_o);
      std::vector<int> actions{static_cast<int>(rng.uniform_int(5)), static_cast<int>(rng.uniform_int(5))};
      if (w.step(actions, obs, rewards).done()) break;
    }
  }
}

namespace {

// O and I plus L (M4 of the I turned down under M3) and J (turned up above it).
sm::ShapeSet four_shapes() {
  sm::ShapeSet s = sm::ShapeSet::smorphi();
  s.add_shape({"L", {{0, 0}, {1, 0}, {2, 0}, {2, 1}}});
  s.add_transition("I", "L", {3}, {3, 1}, 2);
  s.add_transition("L", "I", {3}, {3, 1}, -2);
  return s;
}

}  // namespace

TEST_CASE("A three-shape robot: footprints, legal and blocked transitions, action count", "[smorphi][shapes]") {
  const sm::ShapeSet s = four_shapes();
  REQUIRE(s.size() == 3);
  CHECK(s.max_transitions_from() == 2);  // I -> O and I -> L
  const sm::Transition& to_l = s.transitions()[2];
  // M4 swings 180 degrees about the corner under the M3-M4 joint.
  CHECK(to_l.workspace == std::vector<Cell>{{3, 0}, {4, 0}, {2, 1}, {3, 1}, {4, 1}, {2, 2}, {3, 2}});
  CHECK(s.transitions()[3].workspace == to_l.workspace);

  Options options;
  options.shapes = s;
  Scenario w(open_map(10, 10), {{{2, 2}, shape_i}}, {}, options);
  CHECK(w.world().action_count(0) == 6);
  CHECK(w.world().observation_size() == 6 * 36 + 3 + 2 + 3);
  w.step({reconfigure + 1});  // I's second transition: to L
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 2}, 2});
  CHECK(w.cells(0) == std::vector<Cell>{{2, 2}, {3, 2}, {4, 2}, {4, 3}});
  CHECK(w.reward(0) == 10.0);  // only M4 moved, onto a new cell
  w.step({reconfigure + 1});   // L has one transition: the second slot is unavailable
  CHECK_FALSE(w.legal(0));
  w.step({down});
  CHECK(w.pose(0) == Pose{{2, 3}, 2});
  w.step({reconfigure});  // L -> I
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 3}, shape_i});
  w.step({reconfigure});  // I -> O
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 3}, shape_o});
  w.step({reconfigure + 1});  // O has one transition
  CHECK_FALSE(w.legal(0));

  SECTION("a wall in the O workspace outside the L one blocks only I -> O") {
    auto rows = open_map(10, 10);
    rows[3][2] = '@';  // (2, 3) = anchor (2, 2) + (0, 1)
    Scenario b(rows, {{{2, 2}, shape_i}}, {}, options);
    b.step({reconfigure});
    CHECK_FALSE(b.legal(0));
    CHECK(b.pose(0) == Pose{{2, 2}, shape_i});
    b.step({reconfigure + 1});
    CHECK(b.legal(0));
    CHECK(b.pose(0) == Pose{{2, 2}, 2});
  }
  SECTION("a wall in the L workspace blocks I -> L") {
    auto rows = open_map(10, 10);
    rows[4][4] = '@';  // (4, 4) = anchor (2, 2) + (2, 2)
    Scenario b(rows, {{{2, 2}, shape_i}}, {}, options);
    b.step({reconfigure + 1});
    CHECK_FALSE(b.legal(0));
  }
  SECTION("the action mask knows the shapes' transitions") {
    Options masked = options;
    masked.mask = sm::MaskMode::knowledge;
    Scenario m(open_map(10, 10), {{{2, 2}, shape_o}}, {}, masked);
    std::vector<std::uint8_t> mask(6);
    m.world().action_mask(mask);
    CHECK(mask == std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0});
  }
}

TEST_CASE("A shape table refuses transitions that do not land on the target shape", "[smorphi][shapes]") {
  sm::ShapeSet s = sm::ShapeSet::smorphi();
  CHECK_THROWS_WITH(s.add_shape({"O", {{0, 0}, {1, 0}, {2, 0}, {3, 0}}}), Catch::Contains("exists already"));
  CHECK_THROWS_WITH(s.add_shape({"X", {{0, 0}, {1, 0}, {2, 0}}}), Catch::Contains("has 3 modules"));
  CHECK_THROWS_WITH(s.add_shape({"Y", {{1, 0}, {0, 0}, {2, 0}, {3, 0}}}), Catch::Contains("at (0, 0)"));
  s.add_shape({"L", {{0, 0}, {1, 0}, {2, 0}, {2, 1}}});
  CHECK_THROWS_WITH(s.add_transition("I", "L", {3}, {3, 1}, 1), Catch::Contains("lands on"));
  CHECK_THROWS_WITH(s.add_transition("I", "Q", {3}, {3, 1}, 2), Catch::Contains("unknown shape 'Q'"));
  CHECK_THROWS_WITH(s.add_transition("I", "L", {3}, {3, 1}, 2, std::vector<Cell>{{3, 0}}),
                    Catch::Contains("is missing"));
}
