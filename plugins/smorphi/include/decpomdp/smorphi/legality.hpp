/// @file legality.hpp
/// @brief The one legality check of the Smorphi world and the placement graph it defines,
/// parameterised by a *map view*: what the caller treats as blocked.
///
/// A robot's configuration space holds its placements (shape, anchor). An action leads
/// from a placement to another: a move when the new placement fits, a reconfiguration when
/// the transition's workspace is clear and the new placement fits. Which cells block is
/// the view's business, so the same check serves
/// - the rules (the true static map, the dynamic obstacles and the other robots: the
///   first check of spec section 3, in dynamics.hpp),
/// - the map analysis (the static map alone: the configuration graph of spec section 5,
///   in map_data.hpp),
/// - what a robot can know (the team's reconstructed map and what it sees: the knowledge
///   mask and the next-step plan, in observation.hpp).
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "decpomdp/smorphi/grid.hpp"
#include "decpomdp/smorphi/shapes.hpp"

namespace decpomdp::smorphi {

/// @brief The four moves, in action order: up (y-1), down (y+1), left (x-1), right (x+1).
inline constexpr std::array<Cell, 4> move_offsets{{{0, -1}, {0, 1}, {-1, 0}, {1, 0}}};

/// @brief The first reconfiguration action: the moves come first, and action
/// `first_reconfiguration + k` takes the current shape's k-th transition.
inline constexpr int first_reconfiguration = static_cast<int>(move_offsets.size());

/// @brief What a view of the map must answer.
///
/// Minimal complete definition: `fits(shape, anchor)`, whether a placement may be entered
/// (any anchor, on the map or not), and `clear(transition, anchor)`, whether a
/// transition's workspace at a robot's current anchor is free enough to sweep.
template <class V>
concept MapView = requires(const V& v, std::size_t index, Cell anchor) {
  { v.fits(index, anchor) } -> std::convertible_to<bool>;
  { v.clear(index, anchor) } -> std::convertible_to<bool>;
};

/// @brief Where one action of the placement graph leads.
struct Step {
  int action = 0;                ///< a move, or first_reconfiguration + k: the k-th transition of the shape
  std::size_t shape = 0;         ///< the shape after it
  Cell anchor;                   ///< the anchor after it
  std::size_t transition = 0;    ///< for a reconfiguration: the transition's index in the set
  /// @brief Whether the step is a reconfiguration.
  /// @return action >= first_reconfiguration.
  [[nodiscard]] bool reconfigures() const noexcept { return action >= first_reconfiguration; }
};

/// @brief The legality check: whether a view allows a step from an anchor (a
/// reconfiguration needs its workspace clear, every step a placement that fits).
/// @param view What blocks.
/// @param from The robot's current anchor.
/// @param step The step.
/// @return true if allowed.
template <MapView V>
[[nodiscard]] bool step_allowed(const V& view, Cell from, const Step& step) {
  return (!step.reconfigures() || view.clear(step.transition, from)) && view.fits(step.shape, step.anchor);
}

/// @brief Where an action leads, if the view allows it (step_allowed()).
/// @param shapes The shape set.
/// @param shape The current shape.
/// @param anchor The current anchor.
/// @param action A move, or first_reconfiguration + k: the current shape's k-th transition.
/// @param may_reconfigure false for a fixed-shape robot (every reconfiguration fails).
/// @param view What blocks.
/// @param step Receives the step when the action is allowed.
/// @return true if the action is allowed.
template <MapView V>
[[nodiscard]] bool allowed(const ShapeSet& shapes, std::size_t shape, Cell anchor, int action, bool may_reconfigure,
                           const V& view, Step& step) {
  if (action < 0) return false;
  if (action < first_reconfiguration) {
    step = {action, shape, anchor + move_offsets[static_cast<std::size_t>(action)], 0};
    return step_allowed(view, anchor, step);
  }
  const auto& out = shapes.transitions_from(shape);
  const auto slot = static_cast<std::size_t>(action - first_reconfiguration);
  if (!may_reconfigure || slot >= out.size()) return false;
  const Transition& t = shapes.transitions()[out[slot]];
  step = {action, t.to, anchor + t.anchor_shift, out[slot]};
  return step_allowed(view, anchor, step);
}

/// @brief Calls `f(step)` for every allowed action of a placement, in action order: its
/// successors in the placement graph of the view.
/// @param shapes The shape set.
/// @param shape The current shape.
/// @param anchor The current anchor.
/// @param may_reconfigure false: moves only.
/// @param view What blocks.
/// @param f Called with each allowed Step.
template <MapView V, class F>
void for_each_step(const ShapeSet& shapes, std::size_t shape, Cell anchor, bool may_reconfigure, const V& view, F&& f) {
  const std::size_t actions = move_offsets.size() + (may_reconfigure ? shapes.transitions_from(shape).size() : 0);
  Step step;
  for (std::size_t a = 0; a < actions; ++a) {
    if (allowed(shapes, shape, anchor, static_cast<int>(a), may_reconfigure, view, step)) f(step);
  }
}

/// @brief Scratch space of first_action(), reused across calls, and the path it found.
struct SearchScratch {
  std::vector<int> first;              ///< per placement id: its plan's first action (-1 unreached)
  std::vector<std::int32_t> queue;     ///< placement ids in breadth-first order
  std::vector<std::int32_t> parent;    ///< per reached placement id: the placement it was reached from
  std::vector<std::int16_t> via;       ///< per reached placement id: the action that reached it
  std::int32_t start = -1;             ///< the last search's start placement id
  std::int32_t goal = -1;              ///< the goal placement id it reached (-1: none)
};

/// @brief Breadth-first search of the placement graph: the first action of a shortest
/// action sequence from a placement to one that satisfies @p goal. Of equally short
/// sequences the one whose actions have the lower indices, first action first, wins.
/// Placement ids are `shape * width * height + y * width + x`.
/// @param shapes The shape set.
/// @param width Map width.
/// @param height Map height.
/// @param shape The start shape.
/// @param anchor The start anchor (on the map).
/// @param may_reconfigure false: moves only.
/// @param view What blocks (it must never let a placement's anchor leave the map).
/// @param goal `goal(shape, anchor)`: whether the search may stop at a placement (the start
/// itself is never a goal).
/// @param scratch Reused buffers; afterwards `goal` and the `parent` and `via` entries from it
/// back to `start` give the whole plan.
/// @return The first action, or -1 when no goal is reachable.
template <MapView V, class Goal>
[[nodiscard]] int first_action(const ShapeSet& shapes, int width, int height, std::size_t shape, Cell anchor,
                               bool may_reconfigure, const V& view, Goal&& goal, SearchScratch& scratch) {
  const auto w = static_cast<std::size_t>(width);
  const std::size_t n = w * static_cast<std::size_t>(height);
  const auto id = [&](std::size_t s, Cell a) {
    return static_cast<std::int32_t>(s * n + static_cast<std::size_t>(a.y) * w + static_cast<std::size_t>(a.x));
  };
  scratch.first.assign(shapes.size() * n, -1);
  scratch.parent.resize(shapes.size() * n);  // read only where `first` says reached
  scratch.via.resize(shapes.size() * n);
  scratch.queue.clear();
  const std::int32_t start = id(shape, anchor);
  scratch.start = start;
  scratch.goal = -1;
  scratch.first[static_cast<std::size_t>(start)] = 0;
  scratch.queue.push_back(start);
  for (std::size_t head = 0; head < scratch.queue.size(); ++head) {
    const auto u = static_cast<std::size_t>(scratch.queue[head]);
    const int inherited = scratch.first[u];
    const std::size_t s = u / n;
    const Cell a{static_cast<int>(u % n % w), static_cast<int>(u % n / w)};
    int found = -1;
    for_each_step(shapes, s, a, may_reconfigure, view, [&](const Step& step) {
      if (found >= 0) return;
      const std::int32_t v = id(step.shape, step.anchor);
      int& first = scratch.first[static_cast<std::size_t>(v)];
      if (first >= 0) return;
      first = head == 0 ? step.action : inherited;
      scratch.parent[static_cast<std::size_t>(v)] = static_cast<std::int32_t>(u);
      scratch.via[static_cast<std::size_t>(v)] = static_cast<std::int16_t>(step.action);
      if (goal(step.shape, step.anchor)) {
        found = first;
        scratch.goal = v;
        return;
      }
      scratch.queue.push_back(v);
    });
    if (found >= 0) return found;
  }
  return -1;
}

}  // namespace decpomdp::smorphi
