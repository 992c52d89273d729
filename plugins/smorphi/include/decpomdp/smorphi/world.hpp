/// @file world.hpp
/// @brief The Smorphi coverage world: a decpomdp::Composed environment made of the
/// CoverageDynamics, one Robot per robot, the MapReconstruction observation model and the
/// Table I reward spec, built from a WorldConfig.
///
/// @code
/// auto map = decpomdp::smorphi::load_map("maps/train/13_1.map");
/// decpomdp::smorphi::WorldConfig config;
/// config.robots = 2;
/// auto world = decpomdp::smorphi::make_world(map, config);
/// decpomdp::ParallelEnv env{std::move(world)};
/// env.reset(7);
/// @endcode
#pragma once

#include <cmath>
#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/compose.hpp"
#include "decpomdp/concepts.hpp"
#include "decpomdp/smorphi/dynamics.hpp"
#include "decpomdp/smorphi/grid.hpp"
#include "decpomdp/smorphi/map_data.hpp"
#include "decpomdp/smorphi/observation.hpp"
#include "decpomdp/smorphi/rewards.hpp"
#include "decpomdp/smorphi/robot.hpp"
#include "decpomdp/smorphi/shapes.hpp"

namespace decpomdp::smorphi {

/// @brief Which action mask a world offers.
enum class MaskMode : std::uint8_t {
  none,       ///< no mask: every action allowed (the default, as in the paper)
  knowledge,  ///< forbids what the robot can know fails (MapReconstruction::action_mask())
  oracle,     ///< the rules' first check on the true state: knowledge no robot has (an ablation)
};

/// @brief The name of a mask mode, as policies and run folders record it.
/// @param mode The mode.
/// @return "none", "knowledge" or "oracle".
[[nodiscard]] inline const char* mask_name(MaskMode mode) noexcept {
  return mode == MaskMode::knowledge ? "knowledge" : mode == MaskMode::oracle ? "oracle" : "none";
}

/// @brief The settings of a world. Unset optional values take the spec's defaults.
struct WorldConfig {
  std::size_t robots = 2;                         ///< N
  std::vector<RobotOptions> robot_options;        ///< empty, or one per robot (fixed shapes)
  std::optional<std::size_t> dynamic_obstacles;   ///< K; default max(1, round(free cells / 60))
  int window = 6;                                 ///< observation window side
  bool next_step = false;                         ///< observations also hold MapReconstruction::planned_action() (an extension)
  bool share_shapes = false;                      ///< robots share their shapes too, and observe them (an extension)
  bool give_way = false;                          ///< next-step plans give way by robot index (ObservationOptions; an extension)
  bool make_way = false;                          ///< with give_way, they also make way (ObservationOptions; an extension)
  std::size_t neighbours = 0;                     ///< K > 0: the team-invariant observation of the K nearest robots (ObservationOptions)
  std::optional<int> max_steps;                   ///< t_s; default 1000 + 50 (N - 2)
  MaskMode mask = MaskMode::none;                 ///< which action mask the world offers
  std::optional<StartState> start;                ///< fixed start instead of random placement
  /// @brief If set, each episode runs on a fresh map from the generator (this size and kind,
  /// seeded from the episode's seed) instead of the world's map, which then only fixes the
  /// shape set (and must be of the same size: observation and state sizes follow it).
  std::optional<GeneratorOptions> generate;
};

/// @brief The spec's default t_s.
/// @param robots N.
/// @return `1000 + 50 (N - 2)`.
[[nodiscard]] inline int default_max_steps(std::size_t robots) noexcept {
  return 1000 + 50 * (static_cast<int>(robots) - 2);
}

/// @brief A Smorphi world with reward spec @p Reward (Table I by default).
/// @tparam Reward A RewardSpec of StepTransition.
template <class Reward = TableOne>
using BasicWorld = decpomdp::Composed<CoverageDynamics, Robot, MapReconstruction, Reward>;

/// @brief The Smorphi world of the spec.
using World = BasicWorld<TableOne>;

/// @brief Builds a world on an analysed map.
/// @tparam Reward The reward spec's type.
/// @param map The map data (shape set included); shared by the world's copies.
/// @param config The settings.
/// @param reward The reward spec.
/// @return The world, reset with seed 0 (call reset with the episode's seed).
template <class Reward = TableOne>
[[nodiscard]] BasicWorld<Reward> make_world(std::shared_ptr<const MapData> map, const WorldConfig& config,
                                            Reward reward = table_one()) {
  if (!map) throw std::invalid_argument("make_world: no map data");
  if (!config.robot_options.empty() && config.robot_options.size() != config.robots) {
    throw std::invalid_argument("make_world: " + std::to_string(config.robot_options.size()) +
                                " robot settings for " + std::to_string(config.robots) + " robots");
  }
  if (map->coverable_count() == 0) throw std::invalid_argument("make_world: the map has no legal robot placement");
  std::vector<Robot> robots;
  robots.reserve(config.robots);
  for (std::size_t r = 0; r < config.robots; ++r) {
    robots.emplace_back(map, config.robot_options.empty() ? RobotOptions{} : config.robot_options[r]);
    if (const auto fixed = robots.back().fixed_shape()) {
      if (map->start_placements(*fixed).empty()) {
        throw std::invalid_argument("make_world: robot " + std::to_string(r) + " is fixed to shape " +
                                    map->shapes().shape(*fixed).name + ", which has no placement in the start component");
      }
      if (config.start && r < config.start->robots.size() && config.start->robots[r].shape != *fixed) {
        throw std::invalid_argument("make_world: robot " + std::to_string(r) + " is fixed to shape " +
                                    map->shapes().shape(*fixed).name + " but starts in another shape");
      }
    }
  }
  DynamicsOptions options;
  options.dynamic_obstacles = config.dynamic_obstacles.value_or(default_dynamic_obstacles(map->free_count()));
  options.max_steps = config.max_steps.value_or(default_max_steps(config.robots));
  options.oracle_mask = config.mask == MaskMode::oracle;
  options.start = config.start;
  if (config.generate) {
    if (config.start) throw std::invalid_argument("make_world: a fixed start needs a fixed map, not generated ones");
    if (config.generate->size != map->width() || config.generate->size != map->height()) {
      throw std::invalid_argument("make_world: generated maps of size " + std::to_string(config.generate->size) +
                                  " in a world built on a " + std::to_string(map->width()) + "x" +
                                  std::to_string(map->height()) + " map");
    }
    options.generate = config.generate;
    options.dynamic_per_map = !config.dynamic_obstacles;
  }
  CoverageDynamics dynamics(map, std::move(options), config.robots);
  ObservationOptions seen{config.window, config.next_step, config.share_shapes, config.mask == MaskMode::knowledge, {}};
  for (const auto& robot : robots) seen.fixed_shape.push_back(robot.fixed_shape() ? 1 : 0);
  seen.neighbours = config.neighbours;
  seen.give_way = config.give_way;
  seen.make_way = config.make_way;
  MapReconstruction observation(*map, std::move(seen));
  return BasicWorld<Reward>(std::move(dynamics), std::move(robots), std::move(observation), std::move(reward));
}

/// @brief Builds a world of the default O/I robot on a map.
/// @param grid The static map.
/// @param config The settings.
/// @return The world.
[[nodiscard]] inline World make_world(Grid grid, const WorldConfig& config) {
  return make_world(std::make_shared<const MapData>(std::move(grid), ShapeSet::smorphi()), config);
}

static_assert(decpomdp::Environment<World>);
static_assert(decpomdp::MaskedEnvironment<World>);
static_assert(decpomdp::ReportsMetrics<World>);

}  // namespace decpomdp::smorphi
