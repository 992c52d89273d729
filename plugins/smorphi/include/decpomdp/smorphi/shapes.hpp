/// @file shapes.hpp
/// @brief Robot shapes and reconfiguration transitions as data.
///
/// A robot is a chain of modules; a shape lists each module's cell relative to the anchor
/// (module M1) in module order. A transition turns one shape into another by rotating some
/// modules about a hinge (a grid point); its workspace is every cell those modules pass
/// over, all of which must be free for the transition to be legal. Adding a shape or a
/// transition is adding a table entry: the world, the observation and the planners read
/// the table.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "decpomdp/smorphi/grid.hpp"

namespace decpomdp::smorphi {

/// @brief Most modules one robot may have.
inline constexpr std::size_t max_modules = 8;

/// @brief One shape: a name and the footprint, relative to the anchor, in module order.
struct Shape {
  std::string name;             ///< short name, used on the command line and in traces ("O", "I")
  std::vector<Cell> footprint;  ///< module cells relative to the anchor; footprint[0] is (0, 0)
};

/// @brief One reconfiguration: the modules in `moving` rotate by `quarter_turns` x 90
/// degrees about `hinge`, turning shape `from` into shape `to`.
struct Transition {
  std::size_t from = 0;                  ///< shape before
  std::size_t to = 0;                    ///< shape after
  std::vector<std::size_t> moving;       ///< 0-based indices of the modules that rotate
  Cell hinge;                            ///< the grid point they rotate about, relative to the anchor
  int quarter_turns = 2;                 ///< +: clockwise on screen (x right, y down); -: counter-clockwise
  Cell anchor_shift;                     ///< new anchor minus old anchor (non-zero only if M1 moves)
  std::vector<Cell> workspace;           ///< cells that must be free, relative to the old anchor
};

namespace detail {

struct Point {
  double x;
  double y;
};

// Area of the intersection of a convex polygon with the unit square [cx, cx+1] x [cy, cy+1]
// (Sutherland-Hodgman clipping, then the shoelace formula).
inline double overlap_with_cell(const std::vector<Point>& polygon, int cx, int cy) {
  std::vector<Point> poly = polygon;
  const auto clip = [&poly](auto inside, auto cross) {
    std::vector<Point> out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Point a = poly[i];
      const Point b = poly[(i + 1) % poly.size()];
      const bool ia = inside(a);
      const bool ib = inside(b);
      if (ia) out.push_back(a);
      if (ia != ib) out.push_back(cross(a, b));
    }
    poly = std::move(out);
  };
  const auto x_cut = [](double x0) {
    return [x0](Point a, Point b) { return Point{x0, a.y + (b.y - a.y) * (x0 - a.x) / (b.x - a.x)}; };
  };
  const auto y_cut = [](double y0) {
    return [y0](Point a, Point b) { return Point{a.x + (b.x - a.x) * (y0 - a.y) / (b.y - a.y), y0}; };
  };
  const double x0 = cx;
  const double x1 = cx + 1.0;
  const double y0 = cy;
  const double y1 = cy + 1.0;
  clip([x0](Point p) { return p.x >= x0; }, x_cut(x0));
  if (!poly.empty()) clip([x1](Point p) { return p.x <= x1; }, x_cut(x1));
  if (!poly.empty()) clip([y0](Point p) { return p.y >= y0; }, y_cut(y0));
  if (!poly.empty()) clip([y1](Point p) { return p.y <= y1; }, y_cut(y1));
  double area = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point a = poly[i];
    const Point b = poly[(i + 1) % poly.size()];
    area += a.x * b.y - b.x * a.y;
  }
  return std::abs(area) / 2.0;
}

// The grid points that are corners of both cells (none, one or two).
inline std::vector<Cell> shared_corners(Cell a, Cell b) {
  std::vector<Cell> out;
  for (int dy = 0; dy <= 1; ++dy) {
    for (int dx = 0; dx <= 1; ++dx) {
      const Cell p{a.x + dx, a.y + dy};
      if (p.x - b.x >= 0 && p.x - b.x <= 1 && p.y - b.y >= 0 && p.y - b.y <= 1) out.push_back(p);
    }
  }
  return out;
}

// Whether the cells form one piece through shared sides.
inline bool edge_connected(const std::vector<Cell>& cells) {
  std::vector<bool> reached(cells.size(), false);
  std::vector<std::size_t> frontier{0};
  reached[0] = true;
  while (!frontier.empty()) {
    const Cell c = cells[frontier.back()];
    frontier.pop_back();
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (!reached[i] && std::abs(cells[i].x - c.x) + std::abs(cells[i].y - c.y) == 1) {
        reached[i] = true;
        frontier.push_back(i);
      }
    }
  }
  return std::all_of(reached.begin(), reached.end(), [](bool r) { return r; });
}

// The cell whose centre a module lands on after rotating about the hinge.
inline Cell rotate_cell(Cell c, Cell hinge, int quarter_turns) {
  // Work in doubled coordinates so cell centres are integers.
  int x = 2 * c.x + 1 - 2 * hinge.x;
  int y = 2 * c.y + 1 - 2 * hinge.y;
  const int turns = ((quarter_turns % 4) + 4) % 4;
  for (int k = 0; k < turns; ++k) {
    // Clockwise on screen (y down): (x, y) -> (-y, x).
    const int nx = -y;
    y = x;
    x = nx;
  }
  return {(x + 2 * hinge.x - 1) / 2, (y + 2 * hinge.y - 1) / 2};
}

}  // namespace detail

/// @brief The cells that modules pass over while rotating about a hinge: each cell whose
/// interior the rotating unit squares overlap (by more than a sliver of 1e-6 cell areas) at
/// some angle of the rotation.
///
/// The rotation is sampled every quarter of a degree; a cell touched only at a point or
/// along an edge is not part of the workspace.
/// @param cells The moving modules' cells before the rotation, relative to the anchor.
/// @param hinge The grid point they rotate about, relative to the anchor.
/// @param quarter_turns The rotation in quarter turns (+ clockwise on screen).
/// @return The swept cells, sorted by y then x.
inline std::vector<Cell> swept_cells(const std::vector<Cell>& cells, Cell hinge, int quarter_turns) {
  std::vector<Cell> out;
  const int steps = 360 * std::abs(quarter_turns);
  const double total = quarter_turns * std::numbers::pi / 2.0;
  for (const Cell c : cells) {
    const std::array<detail::Point, 4> corners{{{double(c.x), double(c.y)},
                                                {double(c.x + 1), double(c.y)},
                                                {double(c.x + 1), double(c.y + 1)},
                                                {double(c.x), double(c.y + 1)}}};
    for (int k = 0; k <= steps; ++k) {
      const double phi = steps == 0 ? 0.0 : total * k / steps;
      const double cs = std::cos(phi);
      const double sn = std::sin(phi);
      std::vector<detail::Point> poly;
      double lo_x = 1e9, lo_y = 1e9, hi_x = -1e9, hi_y = -1e9;
      for (const detail::Point p : corners) {
        const double dx = p.x - hinge.x;
        const double dy = p.y - hinge.y;
        const detail::Point q{hinge.x + dx * cs - dy * sn, hinge.y + dx * sn + dy * cs};
        poly.push_back(q);
        lo_x = std::min(lo_x, q.x);
        lo_y = std::min(lo_y, q.y);
        hi_x = std::max(hi_x, q.x);
        hi_y = std::max(hi_y, q.y);
      }
      for (int y = static_cast<int>(std::floor(lo_y)); y <= static_cast<int>(std::floor(hi_y)); ++y) {
        for (int x = static_cast<int>(std::floor(lo_x)); x <= static_cast<int>(std::floor(hi_x)); ++x) {
          if (std::find(out.begin(), out.end(), Cell{x, y}) != out.end()) continue;
          if (detail::overlap_with_cell(poly, x, y) > 1e-6) out.push_back({x, y});
        }
      }
    }
  }
  std::sort(out.begin(), out.end(), [](Cell a, Cell b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  return out;
}

/// @brief The shapes a robot can take and the transitions between them: the data that
/// defines a reconfigurable robot.
///
/// All shapes have the same number of modules. Each robot action beyond the four moves
/// takes one of the current shape's outgoing transitions (in table order), so the action
/// count is `4 + max_transitions_from()`.
///
/// @code
/// auto shapes = decpomdp::smorphi::ShapeSet::smorphi();   // O and I
/// shapes.add_shape({"L", {{0, 0}, {1, 0}, {2, 0}, {0, 1}}});
/// shapes.add_transition("O", "L", {2}, {1, 1}, -1);       // M3 turns about the corner (1, 1)
/// @endcode
class ShapeSet {
 public:
  /// @brief An empty set (add shapes before use).
  ShapeSet() = default;

  /// @brief The Smorphi robot of the spec: O (`M1 M2 / M4 M3`) and I (`M1 M2 M3 M4`),
  /// with O -> I and I -> O rotating M3 and M4 by 180 degrees about the hinge (2, 1), away
  /// from M1 and M2, and the 14-cell workspace of the spec (section 2).
  /// @return The two-shape set.
  static ShapeSet smorphi() {
    // Built once: add_transition sweeps the turn to check it (about half a millisecond), and
    // the map generator and traces ask for this set often.
    static const ShapeSet paper = [] {
      ShapeSet s;
      s.add_shape({"O", {{0, 0}, {1, 0}, {1, 1}, {0, 1}}});
      s.add_shape({"I", {{0, 0}, {1, 0}, {2, 0}, {3, 0}}});
      const std::vector<Cell> workspace{{2, 0}, {3, 0}, {4, 0}, {0, 1}, {1, 1}, {2, 1}, {3, 1},
                                        {4, 1}, {0, 2}, {1, 2}, {2, 2}, {3, 2}, {1, 3}, {2, 3}};
      s.add_transition("O", "I", {2, 3}, {2, 1}, -2, workspace);
      s.add_transition("I", "O", {2, 3}, {2, 1}, +2, workspace);
      return s;
    }();
    return paper;
  }

  /// @brief Adds a shape.
  /// @param shape Its name (unique, not empty, no `,`) and footprint (distinct cells, the
  /// first (0, 0), as many modules as the shapes already added, at most max_modules; a
  /// chain in module order, each module sharing a corner, its hinge, with the next; all of
  /// them one edge-connected piece).
  /// @return The new shape's index.
  std::size_t add_shape(Shape shape) {
    const std::string where = "ShapeSet::add_shape(\"" + shape.name + "\"): ";
    if (shape.name.empty() || shape.name.find_first_of(", \t\n\"") != std::string::npos) {
      throw std::invalid_argument(where + "a shape name must be non-empty, without spaces, commas or quotes");
    }
    if (find(shape.name)) throw std::invalid_argument(where + "a shape of that name exists already");
    if (shape.footprint.empty() || shape.footprint.size() > max_modules) {
      throw std::invalid_argument(where + "a footprint has 1 to " + std::to_string(max_modules) + " modules");
    }
    if (!shapes_.empty() && shape.footprint.size() != module_count()) {
      throw std::invalid_argument(where + "has " + std::to_string(shape.footprint.size()) + " modules, the set's shapes have " +
                                  std::to_string(module_count()));
    }
    if (shape.footprint.front() != Cell{0, 0}) {
      throw std::invalid_argument(where + "module M1 (the anchor) must be at (0, 0)");
    }
    for (std::size_t i = 0; i < shape.footprint.size(); ++i) {
      for (std::size_t j = i + 1; j < shape.footprint.size(); ++j) {
        if (shape.footprint[i] == shape.footprint[j]) {
          throw std::invalid_argument(where + "modules M" + std::to_string(i + 1) + " and M" + std::to_string(j + 1) +
                                      " share a cell");
        }
      }
    }
    // The modules are a chain: each is hinged to the next at a grid point they share.
    for (std::size_t m = 0; m + 1 < shape.footprint.size(); ++m) {
      if (detail::shared_corners(shape.footprint[m], shape.footprint[m + 1]).empty()) {
        throw std::invalid_argument(where + "modules M" + std::to_string(m + 1) + " and M" + std::to_string(m + 2) +
                                    " are hinged together but share no corner");
      }
    }
    if (!detail::edge_connected(shape.footprint)) {
      throw std::invalid_argument(where + "the modules are not edge-connected (each must share a side with another, "
                                          "in one piece)");
    }
    shapes_.push_back(std::move(shape));
    outgoing_.emplace_back();
    return shapes_.size() - 1;
  }

  /// @brief Adds a transition: the modules @p moving of shape @p from rotate about @p hinge
  /// and must land exactly on shape @p to (possibly shifted, if M1 moves).
  /// @param from Name of the shape before.
  /// @param to Name of the shape after.
  /// @param moving 0-based indices of the rotating modules: the first or the last ones of
  /// the chain (not all), so they turn at one joint.
  /// @param hinge The grid point they rotate about, relative to the anchor: a corner that the
  /// two modules of that joint share. The turning modules must sweep through no module that
  /// stays.
  /// @param quarter_turns Rotation in quarter turns (+ clockwise on screen), not 0.
  /// @param workspace The cells that must be free, relative to the anchor; by default the
  /// cells the moving modules sweep (swept_cells).
  /// @return The new transition's index.
  std::size_t add_transition(std::string_view from, std::string_view to, std::vector<std::size_t> moving, Cell hinge,
                             int quarter_turns, std::optional<std::vector<Cell>> workspace = std::nullopt) {
    const std::string where = "ShapeSet::add_transition(" + std::string(from) + " -> " + std::string(to) + "): ";
    const auto f = find(from);
    const auto t = find(to);
    if (!f || !t) throw std::invalid_argument(where + "unknown shape '" + std::string(f ? to : from) + "'");
    if (*f == *t) throw std::invalid_argument(where + "a transition must change the shape");
    if (quarter_turns == 0 || quarter_turns < -3 || quarter_turns > 3) {
      throw std::invalid_argument(where + "quarter_turns must be one of -3..-1, 1..3");
    }
    const std::vector<Cell>& before = shapes_[*f].footprint;
    const std::vector<Cell>& after = shapes_[*t].footprint;
    std::vector<bool> moves(before.size(), false);
    for (std::size_t m : moving) {
      if (m >= before.size() || moves[m]) {
        throw std::invalid_argument(where + "moving modules must be distinct indices below " +
                                    std::to_string(before.size()));
      }
      moves[m] = true;
    }
    if (moving.empty()) throw std::invalid_argument(where + "no module moves");
    // The hinge model: the modules on one side of a joint of the chain turn about a corner
    // that the joint's two modules share.
    const std::size_t moved = moving.size();
    const bool head = std::all_of(moves.begin(), moves.begin() + static_cast<std::ptrdiff_t>(moved), [](bool b) { return b; });
    const bool tail = std::all_of(moves.end() - static_cast<std::ptrdiff_t>(moved), moves.end(), [](bool b) { return b; });
    if (moved == before.size() || (!head && !tail)) {
      throw std::invalid_argument(where + "the moving modules must be the first or the last ones of the chain "
                                          "(M1..Mk or Mk..Mn, not all)");
    }
    const std::size_t joint = head ? moved - 1 : before.size() - moved - 1;  // the joint between M(joint+1) and M(joint+2)
    const std::vector<Cell> corners = detail::shared_corners(before[joint], before[joint + 1]);
    if (std::find(corners.begin(), corners.end(), hinge) == corners.end()) {
      throw std::invalid_argument(where + "the hinge (" + std::to_string(hinge.x) + ", " + std::to_string(hinge.y) +
                                  ") is not a corner shared by modules M" + std::to_string(joint + 1) + " and M" +
                                  std::to_string(joint + 2) + ", the joint the moving modules turn at");
    }
    // Where every module ends up, relative to the old anchor.
    std::vector<Cell> landed(before.size());
    for (std::size_t m = 0; m < before.size(); ++m) {
      landed[m] = moves[m] ? detail::rotate_cell(before[m], hinge, quarter_turns) : before[m];
    }
    const Cell shift = landed[0];
    for (std::size_t m = 0; m < before.size(); ++m) {
      if (landed[m] != after[m] + shift) {
        throw std::invalid_argument(where + "module M" + std::to_string(m + 1) + " lands on (" +
                                    std::to_string(landed[m].x) + ", " + std::to_string(landed[m].y) +
                                    ") but shape " + std::string(to) + " needs it at (" +
                                    std::to_string(after[m].x + shift.x) + ", " + std::to_string(after[m].y + shift.y) +
                                    ")");
      }
    }
    std::vector<Cell> cells;
    for (std::size_t m : moving) cells.push_back(before[m]);
    std::vector<Cell> swept = swept_cells(cells, hinge, quarter_turns);
    for (std::size_t m = 0; m < before.size(); ++m) {
      if (!moves[m] && std::find(swept.begin(), swept.end(), before[m]) != swept.end()) {
        throw std::invalid_argument(where + "the moving modules would pass through module M" + std::to_string(m + 1) +
                                    " (turn the other way, or about another hinge)");
      }
    }
    std::vector<Cell> ws = workspace ? std::move(*workspace) : std::move(swept);
    for (std::size_t m : moving) {
      for (const Cell c : {before[m], landed[m]}) {
        if (std::find(ws.begin(), ws.end(), c) == ws.end()) {
          throw std::invalid_argument(where + "the workspace must hold the cells module M" + std::to_string(m + 1) +
                                      " leaves and enters, (" + std::to_string(c.x) + ", " + std::to_string(c.y) +
                                      ") is missing");
        }
      }
    }
    std::vector<Cell> sorted = ws;
    const auto by_row = [](Cell a, Cell b) { return a.y != b.y ? a.y < b.y : a.x < b.x; };
    std::sort(sorted.begin(), sorted.end(), by_row);
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
      throw std::invalid_argument(where + "the workspace lists a cell twice");
    }
    transitions_.push_back(Transition{*f, *t, std::move(moving), hinge, quarter_turns, shift, std::move(ws)});
    outgoing_[*f].push_back(transitions_.size() - 1);
    return transitions_.size() - 1;
  }

  /// @brief Number of shapes.
  /// @return The count.
  [[nodiscard]] std::size_t size() const noexcept { return shapes_.size(); }
  /// @brief Modules per robot (0 before the first shape).
  /// @return The module count.
  [[nodiscard]] std::size_t module_count() const noexcept {
    return shapes_.empty() ? 0 : shapes_.front().footprint.size();
  }
  /// @brief One shape.
  /// @param i Shape index.
  /// @return The shape.
  [[nodiscard]] const Shape& shape(std::size_t i) const { return shapes_.at(i); }
  /// @brief All shapes, in index order.
  /// @return The shapes.
  [[nodiscard]] const std::vector<Shape>& shapes() const noexcept { return shapes_; }
  /// @brief All transitions, in index order.
  /// @return The transitions.
  [[nodiscard]] const std::vector<Transition>& transitions() const noexcept { return transitions_; }
  /// @brief The transitions out of a shape, in the order their actions use.
  /// @param shape Shape index.
  /// @return Transition indices.
  [[nodiscard]] const std::vector<std::size_t>& transitions_from(std::size_t shape) const { return outgoing_.at(shape); }
  /// @brief The most transitions out of any one shape: the number of reconfiguration actions.
  /// @return The count.
  [[nodiscard]] std::size_t max_transitions_from() const noexcept {
    std::size_t best = 0;
    for (const auto& out : outgoing_) best = std::max(best, out.size());
    return best;
  }
  /// @brief The index of a shape by name.
  /// @param name The name.
  /// @return The index, or nothing.
  [[nodiscard]] std::optional<std::size_t> find(std::string_view name) const noexcept {
    for (std::size_t i = 0; i < shapes_.size(); ++i) {
      if (shapes_[i].name == name) return i;
    }
    return std::nullopt;
  }

  /// @brief Sets compare shape by shape and transition by transition.
  friend bool operator==(const ShapeSet& a, const ShapeSet& b) {
    if (a.shapes_.size() != b.shapes_.size() || a.transitions_.size() != b.transitions_.size()) return false;
    for (std::size_t i = 0; i < a.shapes_.size(); ++i) {
      if (a.shapes_[i].name != b.shapes_[i].name || a.shapes_[i].footprint != b.shapes_[i].footprint) return false;
    }
    for (std::size_t i = 0; i < a.transitions_.size(); ++i) {
      const Transition& x = a.transitions_[i];
      const Transition& y = b.transitions_[i];
      if (x.from != y.from || x.to != y.to || x.moving != y.moving || x.hinge != y.hinge ||
          x.quarter_turns != y.quarter_turns || x.workspace != y.workspace) {
        return false;
      }
    }
    return true;
  }

 private:
  std::vector<Shape> shapes_;
  std::vector<Transition> transitions_;
  std::vector<std::vector<std::size_t>> outgoing_;
};

}  // namespace decpomdp::smorphi
