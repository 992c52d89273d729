// The greedy planner, the yardstick of the learned policies: full coverage on every
// shipped map with dynamic obstacles on.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/smorphi/evaluate.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "greedy_maps.hpp"

TEST_CASE("Greedy covers every shipped map fully with dynamic obstacles, one episode each", "[smorphi][greedy]") {
  greedy_maps::check_all(1, 17);
}

TEST_CASE("Random actions rarely cover a map fully: the planner is the yardstick", "[smorphi][greedy]") {
  namespace sm = decpomdp::smorphi;
  auto map = std::make_shared<const sm::MapData>(sm::load_map(greedy_maps::dir() / "train/13_1.map"),
                                                 sm::ShapeSet::smorphi());
  sm::WorldConfig config;
  config.max_steps = 300;
  sm::World world = sm::make_world(map, config);
  sm::RandomController random;
  sm::GreedyController greedy;
  const auto r = sm::evaluate(world, random, 3, 1);
  const auto g = sm::evaluate(world, greedy, 3, 1);
  CHECK(g.success_rate == 1.0);
  CHECK(g.mean_coverage > r.mean_coverage);
  CHECK(g.mean_return > r.mean_return);
  // The same seed gives the same evaluation.
  const auto again = sm::evaluate(world, greedy, 3, 1);
  CHECK(again.mean_steps == g.mean_steps);
  CHECK(again.mean_return == g.mean_return);
}

namespace {

// Labels every step of an episode that random moves play (the states a learner reaches, as
// in imitation): the planner stalls, plans jointly and follows joint plans from states it
// did not lead to.
std::vector<int> planner_labels_under_random_moves(const decpomdp::smorphi::World& start, std::uint64_t seed) {
  namespace sm = decpomdp::smorphi;
  sm::World world = start;
  const std::size_t n = world.num_agents();
  std::vector<float> obs(n * world.observation_size()), rewards(n);
  std::vector<std::uint8_t> mask(n * world.max_action_count(), 1);
  std::vector<int> labels(n), moves(n), all;
  sm::GreedyController planner;
  sm::RandomController random;
  world.reset(seed, obs);
  planner.reset(seed);
  random.reset(seed + 1);
  for (;;) {
    world.action_mask(mask);
    const sm::Decision d{world.world(), world.agents(), obs, world.observation_size(), mask, world.max_action_count()};
    planner.act(d, labels);
    random.act(d, moves);
    all.insert(all.end(), labels.begin(), labels.end());
    if (world.step(moves, obs, rewards).done()) break;
  }
  return all;
}

}  // namespace

TEST_CASE("The planner labels states it did not lead to, on any map, the same way each time", "[smorphi][greedy]") {
  // Its coupled search once read a reconfiguration workspace off the map's edge (caught
  // here by AddressSanitizer, and in release builds as labels that changed with the heap).
  namespace sm = decpomdp::smorphi;
  sm::WorldConfig config;
  config.robots = 2;
  config.mask = sm::MaskMode::knowledge;
  config.max_steps = 1000;
  config.generate = sm::GeneratorOptions{};
  config.generate->size = 13;
  const sm::World world = sm::make_world(
      std::make_shared<const sm::MapData>(sm::load_map(greedy_maps::dir() / "train/13_1.map"), sm::ShapeSet::smorphi()),
      config);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const std::vector<int> first = planner_labels_under_random_moves(world, seed);
    std::vector<std::unique_ptr<int[]>> heap;  // a different heap for the second run
    for (int k = 0; k < 50; ++k) heap.push_back(std::make_unique<int[]>(static_cast<std::size_t>(k % 9 + 1)));
    const std::vector<int> second = planner_labels_under_random_moves(world, seed);
    REQUIRE(first.size() >= 2 * 200);  // long enough to stall and plan jointly
    CHECK(first == second);
    for (int a : first) REQUIRE((a >= 0 && a < 5));
  }
}

TEST_CASE("The plan follower takes each robot's planned action, and a random allowed one without a plan",
          "[smorphi][greedy]") {
  namespace sm = decpomdp::smorphi;
  sm::WorldConfig config;
  config.robots = 3;
  config.mask = sm::MaskMode::knowledge;
  config.next_step = true;
  config.share_shapes = true;
  config.give_way = true;
  config.make_way = true;
  config.generate = sm::GeneratorOptions{};
  config.generate->size = 16;
  sm::World world = sm::make_world(
      std::make_shared<const sm::MapData>(sm::load_map(greedy_maps::dir() / "train/16_1.map"), sm::ShapeSet::smorphi()),
      config);
  const std::size_t n = world.num_agents();
  std::vector<float> obs(n * world.observation_size()), rewards(n);
  std::vector<std::uint8_t> mask(n * world.max_action_count(), 1);
  std::vector<int> actions(n);
  sm::PlanFollower follower;
  world.reset(7, obs);
  follower.reset(7);
  std::size_t planned = 0;
  std::size_t unplanned = 0;
  for (bool done = false; !done;) {
    world.action_mask(mask);
    follower.act({world.world(), world.agents(), obs, world.observation_size(), mask, world.max_action_count()}, actions);
    for (std::size_t r = 0; r < n; ++r) {
      const auto plan = world.observation_model().planned_action(world.world(), r);
      if (plan) {
        REQUIRE(actions[r] == *plan);
        ++planned;
      } else {
        REQUIRE(mask[r * world.max_action_count() + static_cast<std::size_t>(actions[r])] == 1);
        ++unplanned;
      }
    }
    done = world.step(actions, obs, rewards).done();
  }
  CHECK(world.world().complete());
  CHECK(planned > 100);
  CHECK(unplanned > 0);
}
