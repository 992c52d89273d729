/// @file replay.hpp
/// @brief Plays a recorded episode (a trace) again in a world, step by step, so that what the
/// world computes along the way (each robot's observation, its next-step plan, its mask) can
/// be read at every step of an episode a policy played.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "decpomdp/smorphi/trace.hpp"
#include "decpomdp/smorphi/world.hpp"

namespace decpomdp::smorphi {

namespace detail {

// What differs between two frames, or an empty string.
inline std::string frame_difference(const TraceFrame& world, const TraceFrame& trace) {
  for (std::size_t r = 0; r < trace.robots.size(); ++r) {
    const TraceRobot& a = world.robots[r];
    const TraceRobot& b = trace.robots[r];
    if (a.shape != b.shape || a.cells != b.cells) {
      return "robot " + std::to_string(r) + " is " + b.shape + " at (" + std::to_string(b.cells.front().x) + "," +
             std::to_string(b.cells.front().y) + ") in the trace, " + a.shape + " at (" +
             std::to_string(a.cells.front().x) + "," + std::to_string(a.cells.front().y) + ") in the world";
    }
  }
  if (world.dynamic != trace.dynamic) return "the dynamic obstacles differ";
  if (world.covered != trace.covered) {
    return std::to_string(trace.covered) + " covered cells in the trace, " + std::to_string(world.covered) +
           " in the world";
  }
  return {};
}

}  // namespace detail

/// @brief Plays a trace's joint actions again in @p world, reset with the trace's seed, and
/// checks after the reset and after every step that the world holds the trace's robots,
/// dynamic obstacles and covered cells.
///
/// The trace holds the map, the team, the seed and t_s, not the number of dynamic obstacles,
/// the fixed shapes or the observation options: the world must be built with the ones the
/// episode was played with (the observation options change no step, only what the robots
/// observe).
/// @tparam Reward The world's reward spec.
/// @tparam Visit Callable as `visit(const WorldState&, std::span<const float> observations,
/// const TraceFrame& step)`: the world before the step, every robot's observation one after
/// another (world.observation_size() each, as the robots saw them) and the trace's step line.
/// @param trace The trace.
/// @param source The trace's name in messages (its file).
/// @param world The world to play it in.
/// @param visit Called before each step.
/// @throws TraceError naming @p source, the line and what differs, at the first line the
/// world does not reproduce (another team, map, shape set, number of dynamic obstacles or
/// fixed shapes), or an action outside the world's.
template <class Reward, class Visit>
void replay_trace(const Trace& trace, const std::string& source, BasicWorld<Reward>& world, Visit&& visit) {
  const std::size_t n = world.num_agents();
  const auto fail = [&](std::size_t line, const std::string& what) {
    throw TraceError(source + ":" + std::to_string(line) + ": " + what +
                     " (the world is not the trace's: its map, team, shapes, dynamic obstacles or fixed shapes)");
  };
  if (trace.agents != n) fail(1, std::to_string(trace.agents) + " robots in the trace, " + std::to_string(n) + " in the world");
  std::vector<float> observations(n * world.observation_size());
  std::vector<float> rewards(n);
  world.reset(trace.seed, observations);
  if (const std::string d = detail::frame_difference(trace_frame(world.world()), trace.reset); !d.empty()) fail(2, d);
  const int actions = static_cast<int>(world.max_action_count());
  for (std::size_t i = 0; i < trace.steps.size(); ++i) {
    const TraceFrame& step = trace.steps[i];
    const std::size_t line = i + 3;  // the header and the reset line come first
    for (int a : step.actions) {
      if (a < 0 || a >= actions) fail(line, "action " + std::to_string(a) + " is not one of the world's " + std::to_string(actions));
    }
    visit(world.world(), std::span<const float>(observations), step);
    const StepOutcome outcome = world.step(step.actions, observations, rewards);
    if (const std::string d = detail::frame_difference(trace_frame(world.world()), step); !d.empty()) {
      fail(line, "after step " + std::to_string(step.t) + " " + d);
    }
    if (outcome.done() && i + 1 < trace.steps.size()) fail(line, "the world ends the episode at step " + std::to_string(step.t));
  }
}

}  // namespace decpomdp::smorphi
