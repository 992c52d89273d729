/// @file observation.hpp
/// @brief What each robot observes and the centralised critic's global state (spec section
/// 7), built on the map the team reconstructs: the union of every robot's windows so far.
///
/// Observation of robot `i` (window `w`, `S` shapes, `N` robots), all floats:
///
/// | offset | length | content |
/// |---|---|---|
/// | 0 | 6 w² | six w × w planes, row-major from the window's top-left cell: 0 static obstacle or off the map, 1 dynamic obstacle, 2 free uncovered, 3 free covered, 4 own module, 5 other robot's module (one-hot per cell) |
/// | 6 w² | S | own shape, one-hot |
/// | 6 w² + S | 2 N | anchors `(x / W, y / H)`, own first, then the others in index order |
/// | 6 w² + S + 2 N | (N - 1) S | only with the shared-shapes option: the other robots' shapes, one-hot each, in index order |
///
/// With `neighbours` = K > 0 (the team-invariant layout, an extension) the two rows above
/// become these, so that the length depends on neither the team nor the map size:
///
/// | offset | length | content |
/// |---|---|---|
/// | 6 w² + S | 2 + 3 K | own anchor `(x / W, y / H)`, then K slots, nearest other robot first (Manhattan distance between anchors, ties to the lower index): `(dx / W, dy / H, 1)` relative to the own anchor; an empty slot (fewer than K others) is all zero |
/// | 6 w² + S + 2 + 3 K | K S | only with the shared-shapes option: the shape of each slot's robot, one-hot (zero for an empty slot) |
///
/// Then, in both layouts:
///
/// | offset | length | content |
/// |---|---|---|
/// | `nearest` | 3 | nearest known uncovered cell: `(dx / W, dy / H, none)`; `none` = 1 (and dx = dy = 0) when no uncovered cell is known |
/// | `nearest` + 3 | A | only with the next-step option (an extension of the paper's observation): planned_action() one-hot over the robot's A actions; all zero when there is none |
///
/// Global state (`W × H` map):
///
/// | offset | length | content |
/// |---|---|---|
/// | 0 | 6 W H | six W × H planes, row-major: 0 unknown, 1 known static obstacle, 2 known free uncovered, 3 known free covered, 4 robot module (any robot), 5 dynamic obstacle |
/// | 6 W H | N (2 + S) | per robot: `x / W`, `y / H`, shape one-hot |
/// | 6 W H + N (2 + S) | 2 | coverage (covered / coverable, 0 to 1) and `t / t_s` |
///
/// *What a robot knows* (spec section 7) is what its observation, the knowledge mask and
/// the plan use, and nothing else: the reconstructed map (the union of the team's windows
/// so far), what its own window shows now (dynamic obstacles and other robots' modules), the
/// other robots' anchors (shared every step) and, with the shared-shapes option, their
/// shapes. Only write_state(), for a centralised critic in training, reads the true state.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "decpomdp/concepts.hpp"
#include "decpomdp/smorphi/dynamics.hpp"
#include "decpomdp/smorphi/legality.hpp"

namespace decpomdp::smorphi {

/// @brief Offsets of the parts of one robot's observation.
struct ObservationLayout {
  std::size_t window = 6;     ///< window side w
  std::size_t planes = 0;     ///< offset of the six window planes (0)
  std::size_t shape = 0;      ///< offset of the shape one-hot
  std::size_t positions = 0;  ///< offset of the anchors
  std::size_t shapes = 0;     ///< offset of the other robots' shapes (equal to nearest when they are not shared)
  std::size_t nearest = 0;    ///< offset of the nearest-uncovered triple
  std::size_t next_step = 0;  ///< offset of the planned-action one-hot (equal to size when the option is off)
  std::size_t size = 0;       ///< total length
};

/// @brief Offsets of the parts of the global state.
struct StateLayout {
  std::size_t planes = 0;  ///< offset of the six map planes (0)
  std::size_t robots = 0;  ///< offset of the per-robot block (2 + S each)
  std::size_t extras = 0;  ///< offset of coverage and time
  std::size_t size = 0;    ///< total length
};

/// @brief The cell categories of the window planes, in plane order.
enum class WindowCell : std::uint8_t {
  obstacle = 0,     ///< static obstacle or off the map
  dynamic = 1,      ///< dynamic obstacle
  uncovered = 2,    ///< free, not covered yet
  covered = 3,      ///< free, covered
  own = 4,          ///< a module of the observing robot
  other_robot = 5,  ///< a module of another robot
};

/// @brief Planes of the window (one per WindowCell), the observation's first features.
inline constexpr std::size_t window_planes = static_cast<std::size_t>(WindowCell::other_robot) + 1;

/// @brief Settings of the observation model.
struct ObservationOptions {
  int window = 6;                         ///< window side (at least 1)
  bool next_step = false;                 ///< also observe planned_action() (an extension)
  bool share_shapes = false;              ///< robots share their shapes as well as their anchors (observed; an extension)
  bool knowledge_mask = false;            ///< offer the knowledge mask (action_mask())
  std::vector<std::uint8_t> fixed_shape;  ///< empty, or per robot: non-zero if it never reconfigures
  /// 0: every robot's anchor in index order (the paper's layout, whose length grows with the
  /// team); K > 0: the K nearest other robots, relative to the robot (team-invariant)
  std::size_t neighbours = 0;
  /// the next-step plans give way by robot index (planned_action(); an extension that needs
  /// next_step and share_shapes)
  bool give_way = false;
  /// with give_way, the plans also make way (planned_action(): robots without a plan step
  /// out of the way of one that waits for them; an extension)
  bool make_way = false;
};

/// @brief The observation model: egocentric windows plus the team's reconstructed map;
/// models decpomdp::ObservationModel and decpomdp::StateModel over WorldState.
///
/// It keeps memory (the reconstructed map): the environment calls reset() after each reset
/// and update() after each step. One object serves one environment (it has scratch space).
class MapReconstruction {
 public:
  /// @brief A model for a map.
  /// @param map The map it observes (a later reset on another map adapts).
  /// @param options The settings.
  explicit MapReconstruction(const MapData& map, ObservationOptions options = {}) : options_(std::move(options)) {
    if (options_.window < 1) throw std::invalid_argument("MapReconstruction: the window side must be at least 1");
    if (options_.give_way && !(options_.next_step && options_.share_shapes)) {
      throw std::invalid_argument("MapReconstruction: plans that give way need the next-step and shared-shapes options");
    }
    if (options_.make_way && !options_.give_way) {
      throw std::invalid_argument("MapReconstruction: plans that make way need the give-way option");
    }
    prepare(map);
  }

  /// @brief The settings.
  /// @return The options it was built with.
  [[nodiscard]] const ObservationOptions& options() const noexcept { return options_; }
  /// @brief The window side.
  /// @return w.
  [[nodiscard]] int window() const noexcept { return options_.window; }
  /// @brief Whether observations hold the planned action.
  /// @return The option.
  [[nodiscard]] bool next_step() const noexcept { return options_.next_step; }
  /// @brief Whether robots share their shapes (and observe them).
  /// @return The option.
  [[nodiscard]] bool share_shapes() const noexcept { return options_.share_shapes; }
  /// @brief Whether the knowledge mask is on.
  /// @return The option.
  [[nodiscard]] bool knowledge_mask() const noexcept { return options_.knowledge_mask; }
  /// @brief Whether the next-step plans give way by robot index.
  /// @return The option.
  [[nodiscard]] bool give_way() const noexcept { return options_.give_way; }
  /// @brief Whether the next-step plans also make way.
  /// @return The option.
  [[nodiscard]] bool make_way() const noexcept { return options_.make_way; }
  /// @brief The nearest-robot slots of the team-invariant layout.
  /// @return K, or 0 for the paper's layout.
  [[nodiscard]] std::size_t neighbours() const noexcept { return options_.neighbours; }

  /// @brief The observation layout in a world.
  /// @param state The world.
  /// @return The offsets.
  [[nodiscard]] ObservationLayout observation_layout(const WorldState& state) const noexcept {
    ObservationLayout l;
    l.window = static_cast<std::size_t>(options_.window);
    l.planes = 0;
    l.shape = window_planes * l.window * l.window;
    l.positions = l.shape + state.map->shapes().size();
    const std::size_t others = options_.neighbours > 0 ? options_.neighbours : state.robots() - 1;
    l.shapes = l.positions + 2 + (options_.neighbours > 0 ? 3 : 2) * others;
    l.nearest = l.shapes + (options_.share_shapes ? others * state.map->shapes().size() : 0);
    l.next_step = l.nearest + 3;
    l.size = l.next_step + (options_.next_step ? move_offsets.size() + state.map->shapes().max_transitions_from() : 0);
    return l;
  }
  /// @brief The global state layout in a world.
  /// @param state The world.
  /// @return The offsets.
  [[nodiscard]] StateLayout state_layout(const WorldState& state) const noexcept {
    StateLayout l;
    l.robots = 6 * state.map->cells();
    l.extras = l.robots + state.robots() * (2 + state.map->shapes().size());
    l.size = l.extras + 2;
    return l;
  }

  /// @brief Length of one robot's observation.
  /// @param state The world.
  /// @return The size.
  [[nodiscard]] std::size_t observation_size(const WorldState& state) const noexcept {
    return observation_layout(state).size;
  }
  /// @brief Length of the global state.
  /// @param state The world.
  /// @return The size.
  [[nodiscard]] std::size_t state_size(const WorldState& state) const noexcept { return state_layout(state).size; }

  /// @brief Forgets the map and adds the robots' first windows.
  /// @param state The world after a reset.
  void reset(const WorldState& state) {
    prepare(*state.map);
    std::fill(known_.begin(), known_.end(), 0);
    std::fill(known_covered_.begin(), known_covered_.end(), 0);
    update(state);
  }

  /// @brief Adds every robot's current window to the map.
  /// @param state The world after a step.
  void update(const WorldState& state) {
    ++updates_;
    const MapData& map = *state.map;
    const int w = map.width();
    const int h = map.height();
    for (std::size_t r = 0; r < state.robots(); ++r) {
      const Cell o = window_origin(state, r);
      const int x0 = std::max(o.x, 0);
      const int x1 = std::min(o.x + options_.window, w);
      const int y0 = std::max(o.y, 0);
      const int y1 = std::min(o.y + options_.window, h);
      for (int y = y0; y < y1; ++y) {
        std::uint64_t* known = known_.data() + static_cast<std::size_t>(y) * words_;
        std::uint64_t* kc = known_covered_.data() + static_cast<std::size_t>(y) * words_;
        const std::uint8_t* covered = state.covered.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
        for (int x = x0; x < x1; ++x) {
          const std::uint64_t bit = std::uint64_t{1} << (static_cast<unsigned>(x) & 63U);
          known[x >> 6] |= bit;
          if (covered[x] != 0) kc[x >> 6] |= bit;
        }
      }
    }
  }

  /// @brief The top-left cell of a robot's window: the window's centre is the centre of the
  /// robot's bounding box; when the window and the box differ in parity along an axis the
  /// extra row (or column) lies below (or right of) the box.
  /// @param state The world.
  /// @param robot Robot index.
  /// @return The window's top-left cell (may lie off the map).
  [[nodiscard]] Cell window_origin(const WorldState& state, std::size_t robot) const noexcept {
    const Pose& p = state.poses[robot];
    const Box& b = boxes_[p.shape];
    return {p.anchor.x + b.min.x - floor_half(options_.window - b.width), p.anchor.y + b.min.y - floor_half(options_.window - b.height)};
  }

  /// @brief Whether a cell is on the reconstructed map.
  /// @param c A cell on the map.
  /// @return true once some robot's window held it.
  [[nodiscard]] bool known(Cell c) const noexcept { return bit(known_, c); }
  /// @brief Whether a cell is known to be covered.
  /// @param c A cell on the map.
  /// @return true if a window held it while it was covered.
  [[nodiscard]] bool known_covered(Cell c) const noexcept { return bit(known_covered_, c); }

  /// @brief The nearest known free uncovered cell by 4-connected path length from the
  /// robot's anchor over cells not known to be obstacles (unknown cells count as passable,
  /// the map's edge does not); ties go to the smallest y, then x.
  /// @param state The world.
  /// @param robot Robot index.
  /// @return The cell, or nothing if no such cell is reachable.
  [[nodiscard]] std::optional<Cell> nearest_uncovered(const WorldState& state, std::size_t robot) const {
    // Breadth-first by whole rows of bits: the frontier and the visited set keep one padding
    // row above and below the map (always zero), so a row's neighbours need no bounds checks.
    const int h = state.map->height();
    const std::size_t wpr = words_;
    const auto row = [wpr](std::uint64_t* bits, int y) { return bits + static_cast<std::size_t>(y + 1) * wpr; };
    std::uint64_t* front = front_.data();
    std::uint64_t* next = next_.data();
    std::uint64_t* visited = visited_.data();
    std::fill(front_.begin(), front_.end(), std::uint64_t{0});
    std::fill(next_.begin(), next_.end(), std::uint64_t{0});
    std::fill(visited_.begin(), visited_.end(), std::uint64_t{0});
    const Cell a = state.poses[robot].anchor;
    const std::uint64_t start = std::uint64_t{1} << (static_cast<unsigned>(a.x) & 63U);
    row(front, a.y)[a.x >> 6] = start;
    row(visited, a.y)[a.x >> 6] = start;
    int lo = a.y;
    int hi = a.y;
    for (;;) {
      for (int y = lo; y <= hi; ++y) {
        const std::size_t map_row = static_cast<std::size_t>(y) * wpr;
        const std::uint64_t* f = row(front, y);
        for (std::size_t k = 0; k < wpr; ++k) {
          const std::uint64_t hit = f[k] & known_[map_row + k] & ~static_[map_row + k] & ~known_covered_[map_row + k];
          if (hit != 0) return Cell{static_cast<int>(k * 64 + static_cast<std::size_t>(std::countr_zero(hit))), y};
        }
      }
      const int nlo = std::max(lo - 1, 0);
      const int nhi = std::min(hi + 1, h - 1);
      int first = -1;
      int last = -1;
      for (int y = nlo; y <= nhi; ++y) {
        const std::size_t map_row = static_cast<std::size_t>(y) * wpr;
        const std::uint64_t* up = row(front, y - 1);
        const std::uint64_t* mid = row(front, y);
        const std::uint64_t* down = row(front, y + 1);
        std::uint64_t* fresh_row = row(next, y);
        std::uint64_t* seen = row(visited, y);
        bool any = false;
        for (std::size_t k = 0; k < wpr; ++k) {
          std::uint64_t spread = mid[k] | (mid[k] << 1U) | (mid[k] >> 1U) | up[k] | down[k];
          if (k > 0) spread |= mid[k - 1] >> 63U;
          if (k + 1 < wpr) spread |= mid[k + 1] << 63U;
          const std::uint64_t fresh = spread & inside_[k] & ~(known_[map_row + k] & static_[map_row + k]) & ~seen[k];
          fresh_row[k] = fresh;
          seen[k] |= fresh;
          any = any || fresh != 0;
        }
        if (any) {
          if (first < 0) first = y;
          last = y;
        }
      }
      if (first < 0) return std::nullopt;
      for (int y = lo; y <= hi; ++y) std::fill(row(front, y), row(front, y) + wpr, std::uint64_t{0});
      std::swap(front, next);
      lo = first;
      hi = last;
    }
  }

  /// @brief The first action of a shortest plan that brings the robot to cover a known
  /// uncovered cell, in its own configuration space as far as it knows it: breadth-first
  /// over placements (shape, anchor) by the four moves and the reconfigurations
  /// (first_action() in the KnownView of planning). A placement may hold no cell off the map,
  /// known to be an obstacle or known to hold another robot (unknown cells count as free, as
  /// for nearest_uncovered()); a reconfiguration needs its whole workspace known and free of
  /// both. The dynamic obstacles are ignored (they move). Of equally short plans the one
  /// whose actions have the lower indices, first action first, wins.
  ///
  /// With the give-way option the robots plan in index order and each gives way to those
  /// before it: the cells that their planned actions enter (the new footprint and, for a
  /// reconfiguration, its workspace) count as held by a robot too. Two robots that would
  /// both step into the one free cell between them (the rules then refuse both, again and
  /// again) no longer plan the same step. With shared shapes every robot knows what the
  /// others know of the robots, so it computes the plans before its own exactly.
  ///
  /// With the make-way option too, the robots make way for one that cannot go on. After
  /// every robot has planned, the first robot without a plan (in index order) that has one
  /// as if the other robots were not there (the plans' cells still held) waits, and the
  /// robots without a plan that stand in any cell of that whole plan (the placements it
  /// enters and the workspaces it sweeps) plan the shortest way out of them, their first
  /// action clear of the robots and the plans' cells; when none of them can, the next such
  /// robot is served instead. Two O robots shut in a small room whose exit only the I passes,
  /// each in the way of the other's reconfiguration, then no longer both wait for ever: one
  /// steps out of the other's way, which can then reconfigure and leave.
  /// @param state The world (read only through what the robot knows).
  /// @param robot Robot index.
  /// @return The action (0 up, 1 down, 2 left, 3 right, first_reconfiguration + k the k-th
  /// reconfiguration of the current shape), or nothing if no known uncovered cell can be reached.
  [[nodiscard]] std::optional<int> planned_action(const WorldState& state, std::size_t robot) const {
    const int action = options_.give_way ? ordered_plans(state)[robot] : plan_of(state, robot);
    if (action < 0) return std::nullopt;
    return action;
  }

  /// @brief The knowledge mask (with the option on; else every flag stays 1): clears the
  /// actions the robot can know fail the rules' first check, step_allowed() in the KnownView
  /// of masking: a footprint cell off the map, known to be a static obstacle or a dynamic
  /// obstacle in the robot's window; a workspace cell that is one of those or known to hold
  /// another robot (a robot's window and the shared anchors, or footprints when shapes are
  /// shared). Unknown cells are allowed: the rules judge them. A move onto another robot's
  /// cell is allowed (that robot may leave). If nothing is left, every action is allowed.
  /// @param state The world (read only through what the robot knows).
  /// @param robot Robot index.
  /// @param mask Its flags (all 1 on entry).
  void action_mask(const WorldState& state, std::size_t robot, std::span<std::uint8_t> mask) const {
    if (!options_.knowledge_mask) return;
    gather_knowledge(state, robot);
    const MapData& map = *state.map;
    const Pose& p = state.poses[robot];
    const KnownView view{this, &map, Purpose::mask};
    bool any = false;
    Step step;
    for (std::size_t a = 0; a < mask.size(); ++a) {
      mask[a] = allowed(map.shapes(), p.shape, p.anchor, static_cast<int>(a), may_reconfigure(robot), view, step) ? 1 : 0;
      any = any || mask[a] != 0;
    }
    if (!any) std::fill(mask.begin(), mask.end(), std::uint8_t{1});
  }

  /// @brief Writes robot @p robot's observation (layout in the file's documentation).
  /// @param state The world.
  /// @param robot Robot index.
  /// @param out Receives observation_size() values.
  void observe(const WorldState& state, std::size_t robot, std::span<float> out) const {
    const MapData& map = *state.map;
    const ObservationLayout l = observation_layout(state);
    std::fill(out.begin(), out.end(), 0.0f);
    const int w = map.width();
    const int h = map.height();
    const Cell o = window_origin(state, robot);
    const std::size_t plane = l.window * l.window;
    const auto own = static_cast<std::uint8_t>(robot + 1);
    std::size_t p = 0;
    for (int wy = 0; wy < options_.window; ++wy) {
      const int y = o.y + wy;
      for (int wx = 0; wx < options_.window; ++wx, ++p) {
        const int x = o.x + wx;
        WindowCell kind = WindowCell::obstacle;
        if (x >= 0 && y >= 0 && x < w && y < h) {
          const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
          const std::uint8_t occ = state.occupancy[i];
          if (map.grid().blocked(i)) {
            kind = WindowCell::obstacle;
          } else if (occ == own) {
            kind = WindowCell::own;
          } else if (occ == dynamic_mark) {
            kind = WindowCell::dynamic;
          } else if (occ != 0) {
            kind = WindowCell::other_robot;
          } else {
            kind = state.covered[i] != 0 ? WindowCell::covered : WindowCell::uncovered;
          }
        }
        out[static_cast<std::size_t>(kind) * plane + p] = 1.0f;
      }
    }
    out[l.shape + state.poses[robot].shape] = 1.0f;
    const float sx = 1.0f / static_cast<float>(w);
    const float sy = 1.0f / static_cast<float>(h);
    const Cell own_anchor = state.poses[robot].anchor;
    out[l.positions] = static_cast<float>(own_anchor.x) * sx;
    out[l.positions + 1] = static_cast<float>(own_anchor.y) * sy;
    const std::vector<std::size_t>& others = observed_others(state, robot);
    const std::size_t slot_width = options_.neighbours > 0 ? 3 : 2;
    const std::size_t shapes = map.shapes().size();
    for (std::size_t slot = 0; slot < others.size(); ++slot) {
      const Pose& other = state.poses[others[slot]];
      float* at = out.data() + l.positions + 2 + slot_width * slot;
      if (options_.neighbours > 0) {
        at[0] = static_cast<float>(other.anchor.x - own_anchor.x) * sx;
        at[1] = static_cast<float>(other.anchor.y - own_anchor.y) * sy;
        at[2] = 1.0f;
      } else {
        at[0] = static_cast<float>(other.anchor.x) * sx;
        at[1] = static_cast<float>(other.anchor.y) * sy;
      }
      if (options_.share_shapes) out[l.shapes + shapes * slot + other.shape] = 1.0f;
    }
    if (const auto target = nearest_uncovered(state, robot)) {
      out[l.nearest] = static_cast<float>(target->x - own_anchor.x) * sx;
      out[l.nearest + 1] = static_cast<float>(target->y - own_anchor.y) * sy;
    } else {
      out[l.nearest + 2] = 1.0f;
    }
    if (options_.next_step) {
      if (const auto action = planned_action(state, robot)) out[l.next_step + static_cast<std::size_t>(*action)] = 1.0f;
    }
  }

  /// @brief Writes the global state (layout in the file's documentation).
  /// @param state The world.
  /// @param out Receives state_size() values.
  void write_state(const WorldState& state, std::span<float> out) const {
    const MapData& map = *state.map;
    const StateLayout l = state_layout(state);
    std::fill(out.begin(), out.end(), 0.0f);
    const std::size_t n = map.cells();
    const auto w = static_cast<std::size_t>(map.width());
    float* planes = out.data();
    std::size_t i = 0;
    for (std::size_t y = 0; y < static_cast<std::size_t>(map.height()); ++y) {
      const std::uint64_t* known = known_.data() + y * words_;
      const std::uint64_t* kc = known_covered_.data() + y * words_;
      for (std::size_t x = 0; x < w; ++x, ++i) {
        const std::uint64_t bit = std::uint64_t{1} << (x & 63U);
        std::size_t category = 0;  // unknown
        if ((known[x >> 6] & bit) != 0) category = map.grid().blocked(i) ? 1 : ((kc[x >> 6] & bit) != 0 ? 3 : 2);
        planes[category * n + i] = 1.0f;
        const std::uint8_t occ = state.occupancy[i];
        if (occ == dynamic_mark) {
          planes[5 * n + i] = 1.0f;
        } else if (occ != 0) {
          planes[4 * n + i] = 1.0f;
        }
      }
    }
    const std::size_t shapes = map.shapes().size();
    const float sx = 1.0f / static_cast<float>(map.width());
    const float sy = 1.0f / static_cast<float>(map.height());
    for (std::size_t r = 0; r < state.robots(); ++r) {
      float* block = out.data() + l.robots + r * (2 + shapes);
      block[0] = static_cast<float>(state.poses[r].anchor.x) * sx;
      block[1] = static_cast<float>(state.poses[r].anchor.y) * sy;
      block[2 + state.poses[r].shape] = 1.0f;
    }
    out[l.extras] = static_cast<float>(state.covered_count) / static_cast<float>(map.coverable_count());
    out[l.extras + 1] = static_cast<float>(state.t) / static_cast<float>(state.max_steps);
  }

 private:
  struct Box {
    Cell min;
    int width = 1;
    int height = 1;
  };

  enum class Purpose : std::uint8_t { mask, plan };

  // What one robot knows of the map as a MapView. For masking, a footprint is refused only
  // on cells known to fail (off the map, known static, a dynamic obstacle in its window);
  // for planning, also on cells known to hold another robot, and dynamic obstacles are
  // ignored. A workspace is refused on any of those cells and, for planning, on unknown ones.
  struct KnownView {
    const MapReconstruction* model;
    const MapData* map;
    Purpose purpose;
    [[nodiscard]] bool fits(std::size_t shape, Cell anchor) const {
      for (const Cell f : map->shapes().shape(shape).footprint) {
        const Cell c = anchor + f;
        if (!map->grid().in_bounds(c)) return false;
        const std::size_t i = map->grid().index(c);
        if (model->bit(model->known_, c) && model->bit(model->static_, c)) return false;
        if (purpose == Purpose::mask ? model->seen_dynamic(i) : model->known_robot(i)) return false;
      }
      return true;
    }
    [[nodiscard]] bool clear(std::size_t transition, Cell anchor) const {
      for (const Cell w : map->shapes().transitions()[transition].workspace) {
        const Cell c = anchor + w;
        if (!map->grid().in_bounds(c)) return false;
        const std::size_t i = map->grid().index(c);
        if (model->bit(model->known_, c) ? model->bit(model->static_, c) : purpose == Purpose::plan) return false;
        if (model->known_robot(i) || (purpose == Purpose::mask && model->seen_dynamic(i))) return false;
      }
      return true;
    }
  };

  // The other robots in the order of the observation's slots: index order in the paper's
  // layout; the nearest `neighbours` by Manhattan distance between anchors (ties to the
  // lower index) in the team-invariant one.
  const std::vector<std::size_t>& observed_others(const WorldState& state, std::size_t robot) const {
    others_.clear();
    for (std::size_t r = 0; r < state.robots(); ++r) {
      if (r != robot) others_.push_back(r);
    }
    if (options_.neighbours == 0) return others_;
    const Cell a = state.poses[robot].anchor;
    const auto distance = [&](std::size_t r) {
      const Cell b = state.poses[r].anchor;
      return std::abs(b.x - a.x) + std::abs(b.y - a.y);
    };
    std::stable_sort(others_.begin(), others_.end(),
                     [&](std::size_t x, std::size_t y) { return distance(x) < distance(y); });
    others_.resize(std::min(others_.size(), options_.neighbours));
    return others_;
  }

  // planned_action() without the plans before it: the search on what `robot` knows, with
  // the cells of claimed_ held by robots too (empty without give_way); with past_others,
  // only those (the other robots ignored).
  int plan_of(const WorldState& state, std::size_t robot, bool past_others = false) const {
    const auto useful = [&](std::size_t shape, Cell anchor) {
      for (const Cell f : state.map->shapes().shape(shape).footprint) {
        const Cell c = anchor + f;
        if (bit(known_, c) && !bit(static_, c) && !bit(known_covered_, c)) return true;
      }
      return false;
    };
    return search(state, robot, !past_others, useful);
  }

  // The search of the placement graph on what `robot` knows, the cells of claimed_ held by
  // robots too (the other robots' own cells only if `robots`), to a placement that satisfies
  // `goal`: first_action() in the KnownView of planning.
  template <class Goal>
  int search(const WorldState& state, std::size_t robot, bool robots, Goal&& goal) const {
    gather_knowledge(state, robot, robots);
    for (const std::size_t cell : claimed_) robot_seen_[cell] = epoch_;
    const MapData& map = *state.map;
    const Pose& p = state.poses[robot];
    return first_action(map.shapes(), map.width(), map.height(), p.shape, p.anchor, may_reconfigure(robot),
                        KnownView{this, &map, Purpose::plan}, goal, search_);
  }

  // With give_way: every robot's plan in index order, each after the claims of those before
  // it. They are the same for every robot's observation of a step, so they are searched once
  // per update() (the model's contract: update() after every change of the world).
  const std::vector<int>& ordered_plans(const WorldState& state) const {
    if (plans_for_ == updates_ && plans_.size() == state.robots()) return plans_;
    plans_for_ = updates_;
    plans_.clear();
    claimed_.clear();
    for (std::size_t r = 0; r < state.robots(); ++r) {
      plans_.push_back(plan_of(state, r));
      if (plans_.back() >= 0) claim(state, r, plans_.back());
    }
    if (options_.make_way) make_way(state);
    return plans_;
  }

  // With make_way, after the plans in index order: the first robot without a plan that has a
  // plan past the others (want_past_others()) which some robot without a plan can step out
  // of (way_out()) is served: those robots get their ways out, and it keeps no plan (it
  // waits for them).
  void make_way(const WorldState& state) const {
    for (std::size_t waiting = 0; waiting < state.robots(); ++waiting) {
      if (plans_[waiting] >= 0 || !want_past_others(state, waiting)) continue;
      bool served = false;
      for (std::size_t r = 0; r < state.robots(); ++r) {
        if (r == waiting || plans_[r] >= 0) continue;
        plans_[r] = way_out(state, r);
        if (plans_[r] >= 0) claim(state, r, plans_[r]);
        served = served || plans_[r] >= 0;
      }
      if (served) return;
    }
  }

  // Stamps (wanted_, want_epoch_) the cells of robot `robot`'s whole plan past the others:
  // every placement it enters and every reconfiguration workspace it sweeps. false if it has
  // no such plan.
  bool want_past_others(const WorldState& state, std::size_t robot) const {
    if (plan_of(state, robot, true) < 0) return false;
    if (++want_epoch_ == 0) {
      std::fill(wanted_.begin(), wanted_.end(), 0U);
      want_epoch_ = 1;
    }
    const MapData& map = *state.map;
    const std::size_t n = map.cells();
    const auto placement = [&](std::int32_t id) {
      const auto i = static_cast<std::size_t>(id);
      return std::pair{i / n, map.grid().cell(i % n)};
    };
    for (std::int32_t v = search_.goal; v != search_.start; v = search_.parent[static_cast<std::size_t>(v)]) {
      const auto [shape, anchor] = placement(v);
      const auto [from_shape, from] = placement(search_.parent[static_cast<std::size_t>(v)]);
      const int action = search_.via[static_cast<std::size_t>(v)];
      const std::size_t t =
          action < first_reconfiguration
              ? 0
              : map.shapes().transitions_from(from_shape)[static_cast<std::size_t>(action - first_reconfiguration)];
      for_entered_cell(map, from, Step{action, shape, anchor, t},
                       [&](std::size_t cell) { wanted_[cell] = want_epoch_; });
    }
    return true;
  }

  // Whether a placement holds a cell of the plan want_past_others() stamped last.
  bool holds_wanted(const MapData& map, std::size_t shape, Cell anchor) const {
    for (const Cell f : map.shapes().shape(shape).footprint) {
      if (wanted_[map.grid().index(anchor + f)] == want_epoch_) return true;
    }
    return false;
  }

  // For a robot standing in wanted cells, the first action of a shortest way to a placement
  // clear of them, on what it knows with the other robots and claimed_ held (the wanted
  // cells are passable on the way: the robot is in them already); -1 if it stands in none or
  // has no way out.
  int way_out(const WorldState& state, std::size_t robot) const {
    const MapData& map = *state.map;
    const Pose& p = state.poses[robot];
    if (!holds_wanted(map, p.shape, p.anchor)) return -1;
    return search(state, robot, true,
                  [&](std::size_t shape, Cell anchor) { return !holds_wanted(map, shape, anchor); });
  }

  // Adds to claimed_ the cells that robot `robot`'s planned action enters, right after
  // plan_of() found it (the view is still that robot's, so the action is allowed in it).
  void claim(const WorldState& state, std::size_t robot, int action) const {
    const MapData& map = *state.map;
    const Pose& p = state.poses[robot];
    Step step;
    if (!allowed(map.shapes(), p.shape, p.anchor, action, may_reconfigure(robot), KnownView{this, &map, Purpose::plan},
                 step)) {
      return;
    }
    for_entered_cell(map, p.anchor, step, [&](std::size_t cell) { claimed_.push_back(cell); });
  }

  // Calls f(cell index) for every cell a step from `from` enters: its new footprint and, for
  // a reconfiguration, the workspace it sweeps.
  template <class F>
  static void for_entered_cell(const MapData& map, Cell from, const Step& step, F&& f) {
    for (const Cell c : map.shapes().shape(step.shape).footprint) f(map.grid().index(step.anchor + c));
    if (!step.reconfigures()) return;
    for (const Cell w : map.shapes().transitions()[step.transition].workspace) f(map.grid().index(from + w));
  }

  [[nodiscard]] bool may_reconfigure(std::size_t robot) const noexcept {
    return robot >= options_.fixed_shape.size() || options_.fixed_shape[robot] == 0;
  }
  [[nodiscard]] bool known_robot(std::size_t cell) const noexcept { return robot_seen_[cell] == epoch_; }
  [[nodiscard]] bool seen_dynamic(std::size_t cell) const noexcept { return dynamic_seen_[cell] == epoch_; }

  // Marks what robot `robot` knows of the others and of the dynamic obstacles now: the
  // modules and obstacles in its window, the others' anchors, and their footprints when
  // shapes are shared; with robots false, the dynamic obstacles only (no robot held).
  void gather_knowledge(const WorldState& state, std::size_t robot, bool robots = true) const {
    const MapData& map = *state.map;
    if (++epoch_ == 0) {  // the stamps wrapped around: forget them all
      std::fill(robot_seen_.begin(), robot_seen_.end(), 0U);
      std::fill(dynamic_seen_.begin(), dynamic_seen_.end(), 0U);
      epoch_ = 1;
    }
    const auto own = static_cast<std::uint8_t>(robot + 1);
    const Cell o = window_origin(state, robot);
    for (int y = std::max(o.y, 0); y < std::min(o.y + options_.window, map.height()); ++y) {
      for (int x = std::max(o.x, 0); x < std::min(o.x + options_.window, map.width()); ++x) {
        const std::size_t i = map.grid().index({x, y});
        const std::uint8_t occ = state.occupancy[i];
        if (occ == dynamic_mark) {
          dynamic_seen_[i] = epoch_;
        } else if (robots && occ != 0 && occ != own) {
          robot_seen_[i] = epoch_;
        }
      }
    }
    for (std::size_t r = 0; r < state.robots() && robots; ++r) {
      if (r == robot) continue;
      const Pose& p = state.poses[r];
      if (!options_.share_shapes) {
        robot_seen_[map.grid().index(p.anchor)] = epoch_;
        continue;
      }
      for (const Cell f : map.shapes().shape(p.shape).footprint) robot_seen_[map.grid().index(p.anchor + f)] = epoch_;
    }
  }

  static int floor_half(int v) noexcept { return v >= 0 ? v / 2 : -((-v + 1) / 2); }

  [[nodiscard]] bool bit(const std::vector<std::uint64_t>& bits, Cell c) const noexcept {
    return ((bits[static_cast<std::size_t>(c.y) * words_ + static_cast<std::size_t>(c.x >> 6)] >>
             (static_cast<unsigned>(c.x) & 63U)) & 1U) != 0;
  }

  // Sizes the bit rows for a map (once per map; a later reset on the same map reuses them).
  void prepare(const MapData& map) {
    if (prepared_for_ == map.serial()) return;
    prepared_for_ = map.serial();
    const int w = map.width();
    const int h = map.height();
    words_ = (static_cast<std::size_t>(w) + 63) / 64;
    const std::size_t total = words_ * static_cast<std::size_t>(h);
    known_.assign(total, 0);
    known_covered_.assign(total, 0);
    static_.assign(total, 0);
    // Two rows more than the map: the padding of nearest_uncovered().
    visited_.assign(total + 2 * words_, 0);
    front_.assign(total + 2 * words_, 0);
    next_.assign(total + 2 * words_, 0);
    inside_.assign(words_, 0);
    for (int x = 0; x < w; ++x) inside_[static_cast<std::size_t>(x >> 6)] |= std::uint64_t{1} << (static_cast<unsigned>(x) & 63U);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (!map.grid().free({x, y})) {
          static_[static_cast<std::size_t>(y) * words_ + static_cast<std::size_t>(x >> 6)] |=
              std::uint64_t{1} << (static_cast<unsigned>(x) & 63U);
        }
      }
    }
    robot_seen_.assign(map.cells(), 0U);
    dynamic_seen_.assign(map.cells(), 0U);
    epoch_ = 0;
    wanted_.assign(map.cells(), 0U);
    want_epoch_ = 0;
    boxes_.clear();
    for (const Shape& s : map.shapes().shapes()) {
      Cell lo = s.footprint.front();
      Cell hi = lo;
      for (const Cell c : s.footprint) {
        lo = {std::min(lo.x, c.x), std::min(lo.y, c.y)};
        hi = {std::max(hi.x, c.x), std::max(hi.y, c.y)};
      }
      boxes_.push_back({lo, hi.x - lo.x + 1, hi.y - lo.y + 1});
    }
  }

  ObservationOptions options_;
  std::uint64_t prepared_for_ = 0;  // MapData::serial() of the map the tables are for
  std::size_t words_ = 0;
  std::vector<Box> boxes_;
  std::vector<std::uint64_t> known_;
  std::vector<std::uint64_t> known_covered_;
  std::vector<std::uint64_t> static_;
  std::vector<std::uint64_t> inside_;
  mutable std::vector<std::uint64_t> visited_;
  mutable std::vector<std::uint64_t> front_;
  mutable std::vector<std::uint64_t> next_;
  mutable SearchScratch search_;                // planned_action()
  mutable std::vector<std::uint32_t> robot_seen_;    // per cell: epoch_ when known to hold another robot
  mutable std::vector<std::uint32_t> dynamic_seen_;  // per cell: epoch_ when a dynamic obstacle is in the window
  mutable std::uint32_t epoch_ = 0;
  mutable std::vector<std::size_t> others_;  // observed_others()
  std::uint64_t updates_ = 0;                 // update() calls (reset() included): what ordered_plans() is for
  mutable std::uint64_t plans_for_ = ~std::uint64_t{0};  // updates_ when plans_ was searched
  mutable std::vector<int> plans_;            // ordered_plans(): per robot, its first action or -1
  mutable std::vector<std::size_t> claimed_;  // ordered_plans(): cells the plans so far enter
  mutable std::vector<std::uint32_t> wanted_;  // make_way(): per cell, want_epoch_ when a waiting robot's plan needs it
  mutable std::uint32_t want_epoch_ = 0;
};

static_assert(decpomdp::ObservationModel<MapReconstruction, WorldState>);
static_assert(decpomdp::StateModel<MapReconstruction, WorldState>);

}  // namespace decpomdp::smorphi
