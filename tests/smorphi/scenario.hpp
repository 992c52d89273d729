// Hand-built Smorphi scenarios for the tests: a map given as rows, robots and dynamic
// obstacles at fixed places, and a way to step it and read what happened.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/smorphi/world.hpp>

namespace scenario {

namespace sm = decpomdp::smorphi;

inline constexpr int up = 0;
inline constexpr int down = 1;
inline constexpr int left = 2;
inline constexpr int right = 3;
inline constexpr int reconfigure = 4;

inline constexpr std::size_t shape_o = 0;
inline constexpr std::size_t shape_i = 1;

// Settings of a scenario beyond the map and the start.
struct Options {
  std::optional<int> max_steps;
  std::vector<sm::RobotOptions> robot_options;
  sm::MaskMode mask = sm::MaskMode::none;
  int window = 6;
  bool next_step = false;
  bool share_shapes = false;
  bool give_way = false;
  bool make_way = false;
  std::size_t neighbours = 0;
  sm::ShapeSet shapes = sm::ShapeSet::smorphi();
};

inline sm::World make(const std::vector<std::string>& rows, std::vector<sm::Pose> robots,
                      std::vector<sm::Cell> dynamic = {}, const Options& options = {}) {
  auto map = std::make_shared<const sm::MapData>(sm::Grid::from_rows(rows), options.shapes);
  sm::WorldConfig config;
  config.robots = robots.size();
  config.robot_options = options.robot_options;
  config.max_steps = options.max_steps;
  config.mask = options.mask;
  config.window = options.window;
  config.next_step = options.next_step;
  config.share_shapes = options.share_shapes;
  config.give_way = options.give_way;
  config.make_way = options.make_way;
  config.neighbours = options.neighbours;
  config.start = sm::StartState{std::move(robots), std::move(dynamic)};
  return sm::make_world(map, config);
}

// A world at its start, stepped by hand.
class Scenario {
 public:
  Scenario(const std::vector<std::string>& rows, std::vector<sm::Pose> robots, std::vector<sm::Cell> dynamic = {},
           const Options& options = {})
      : world_(make(rows, std::move(robots), std::move(dynamic), options)),
        observations_(world_.num_agents() * world_.observation_size()),
        rewards_(world_.num_agents()) {
    world_.reset(1, observations_);
  }

  decpomdp::StepOutcome step(const std::vector<int>& actions) {
    outcome_ = world_.step(actions, observations_, rewards_);
    return outcome_;
  }

  [[nodiscard]] const sm::World& world() const { return world_; }
  [[nodiscard]] const sm::WorldState& state() const { return world_.world(); }
  [[nodiscard]] const sm::MapData& map() const { return *world_.world().map; }
  [[nodiscard]] sm::Pose pose(std::size_t r) const { return world_.world().poses[r]; }
  [[nodiscard]] bool legal(std::size_t r) const { return world_.events().robots[r].legal; }
  [[nodiscard]] double reward(std::size_t r) const { return rewards_[r]; }
  [[nodiscard]] const std::vector<float>& observations() const { return observations_; }
  [[nodiscard]] std::vector<float> observation(std::size_t r) const {
    const std::size_t size = world_.observation_size();
    return {observations_.begin() + static_cast<std::ptrdiff_t>(r * size),
            observations_.begin() + static_cast<std::ptrdiff_t>((r + 1) * size)};
  }
  [[nodiscard]] std::vector<sm::Cell> cells(std::size_t r) const {
    std::vector<sm::Cell> out;
    for (const std::int32_t c : world_.world().robot_cells(r)) out.push_back(map().grid().cell(static_cast<std::size_t>(c)));
    return out;
  }

 private:
  sm::World world_;
  std::vector<float> observations_;
  std::vector<float> rewards_;
  decpomdp::StepOutcome outcome_{};
};

// An open map of w x h free cells.
inline std::vector<std::string> open_map(int w, int h) {
  return std::vector<std::string>(static_cast<std::size_t>(h), std::string(static_cast<std::size_t>(w), '.'));
}

}  // namespace scenario

namespace Catch {
template <>
struct StringMaker<decpomdp::smorphi::Cell> {
  static std::string convert(const decpomdp::smorphi::Cell& c) {
    std::ostringstream out;
    out << '(' << c.x << ", " << c.y << ')';
    return out.str();
  }
};
template <>
struct StringMaker<decpomdp::smorphi::Pose> {
  static std::string convert(const decpomdp::smorphi::Pose& p) {
    std::ostringstream out;
    out << '(' << p.anchor.x << ", " << p.anchor.y << ") shape " << p.shape;
    return out.str();
  }
};
}  // namespace Catch
