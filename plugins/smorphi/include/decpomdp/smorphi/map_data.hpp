/// @file map_data.hpp
/// @brief What the world precomputes about a map for a shape set: which placements are
/// legal, the configuration graph's components, the coverable and narrow cells, and how
/// much robots fixed in one shape can cover (spec sections 5 and 8).
///
/// A *placement* is a shape and an anchor cell; its id is `shape * width * height + cell`.
/// It is legal when all its modules are on free cells. The configuration graph joins
/// placements by moves (one cell up, down, left or right) and by transitions whose
/// workspace is free, all on the static map.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "decpomdp/smorphi/grid.hpp"
#include "decpomdp/smorphi/legality.hpp"
#include "decpomdp/smorphi/shapes.hpp"

namespace decpomdp::smorphi {

/// @brief What the checker reports about a map (`smorphi maps check`).
struct MapReport {
  int width = 0;                           ///< columns
  int height = 0;                          ///< rows
  std::size_t free = 0;                    ///< free cells
  std::size_t coverable = 0;               ///< free cells of the start component's footprints
  std::size_t narrow = 0;                  ///< coverable cells no O placement of the component covers
  std::size_t uncoverable = 0;             ///< free cells that are not coverable
  double obstacle_density = 0.0;           ///< blocked cells / all cells x 100
  std::vector<std::string> shape_names;    ///< the shapes, in index order
  std::vector<double> fixed_coverage;      ///< per shape: best share (%) of coverable cells one robot fixed in it covers
  std::vector<std::size_t> only_by_shape;  ///< per shape: coverable cells no other shape's placement of the component covers
  double fixed_team_coverage = 0.0;        ///< best share (%) a team of one fixed robot per shape covers
  double reconfigurable_coverage = 0.0;    ///< coverable / free x 100
};

/// @brief A map analysed for a shape set; immutable once built and shared by the worlds,
/// planners and tools that use the map.
class MapData {
 public:
  /// @brief Most components per shape the fixed-team figure considers (the largest ones).
  static constexpr std::size_t max_team_components = 64;

  /// @brief Analyses a map.
  /// @param grid The static map.
  /// @param shapes The robot's shapes and transitions (at least one shape).
  MapData(Grid grid, ShapeSet shapes) : grid_(std::move(grid)), shapes_(std::move(shapes)), serial_(next_serial()) {
    if (shapes_.size() == 0) throw std::invalid_argument("MapData: the shape set is empty");
    if (grid_.size() == 0) throw std::invalid_argument("MapData: the map is empty");
    build_tables();
    find_start_component();
    find_fixed_components();
  }

  /// @brief The static map.
  /// @return The grid.
  [[nodiscard]] const Grid& grid() const noexcept { return grid_; }
  /// @brief A number that tells analysed maps apart: distinct for every MapData built in the
  /// process (copies share it), never 0. Caches keyed on it stay right when a map is freed
  /// and another is built at the same address.
  /// @return The serial number.
  [[nodiscard]] std::uint64_t serial() const noexcept { return serial_; }
  /// @brief The shape set.
  /// @return The shapes and transitions.
  [[nodiscard]] const ShapeSet& shapes() const noexcept { return shapes_; }
  /// @brief Map width.
  /// @return Columns.
  [[nodiscard]] int width() const noexcept { return grid_.width(); }
  /// @brief Map height.
  /// @return Rows.
  [[nodiscard]] int height() const noexcept { return grid_.height(); }
  /// @brief Number of cells.
  /// @return `width * height`.
  [[nodiscard]] std::size_t cells() const noexcept { return grid_.size(); }
  /// @brief Modules per robot.
  /// @return The module count.
  [[nodiscard]] std::size_t modules() const noexcept { return shapes_.module_count(); }

  /// @brief The id of a placement.
  /// @param shape Shape index.
  /// @param anchor Anchor cell (on the map).
  /// @return `shape * cells() + index(anchor)`.
  [[nodiscard]] std::size_t placement(std::size_t shape, Cell anchor) const noexcept {
    return shape * cells() + grid_.index(anchor);
  }
  /// @brief Whether a placement is legal on the static map (every module on a free cell).
  /// @param shape Shape index.
  /// @param anchor Any cell.
  /// @return true if legal.
  [[nodiscard]] bool placement_legal(std::size_t shape, Cell anchor) const noexcept {
    return grid_.in_bounds(anchor) && placement_ok_[placement(shape, anchor)] != 0;
  }
  /// @brief Whether a transition's workspace at an anchor is on the map and free of static
  /// obstacles.
  /// @param transition Transition index.
  /// @param anchor Anchor cell (on the map).
  /// @return true if free.
  [[nodiscard]] bool workspace_free(std::size_t transition, Cell anchor) const noexcept {
    return grid_.in_bounds(anchor) && workspace_ok_[transition * cells() + grid_.index(anchor)] != 0;
  }
  /// @brief The index offsets (`dy * width + dx`) of a shape's modules from the anchor's
  /// index; valid for legal placements.
  /// @param shape Shape index.
  /// @return One offset per module.
  [[nodiscard]] const std::int32_t* footprint_deltas(std::size_t shape) const noexcept {
    return footprint_delta_.data() + shape * modules();
  }
  /// @brief The index offsets of a transition's workspace cells from the anchor's index;
  /// valid where workspace_free().
  /// @param transition Transition index.
  /// @return The offsets.
  [[nodiscard]] const std::vector<std::int32_t>& workspace_deltas(std::size_t transition) const {
    return workspace_delta_.at(transition);
  }

  /// @brief Whether a cell is coverable.
  /// @param i Cell index.
  /// @return true if it lies in a footprint of the start component.
  [[nodiscard]] bool coverable(std::size_t i) const noexcept { return coverable_[i] != 0; }
  /// @brief Whether a cell is narrow (coverable, but no O placement of the start component
  /// covers it; O is shape 0 of the set).
  /// @param i Cell index.
  /// @return true if narrow.
  [[nodiscard]] bool narrow(std::size_t i) const noexcept { return narrow_[i] != 0; }
  /// @brief Number of coverable cells.
  /// @return The count.
  [[nodiscard]] std::size_t coverable_count() const noexcept { return coverable_count_; }
  /// @brief Number of narrow cells.
  /// @return The count.
  [[nodiscard]] std::size_t narrow_count() const noexcept { return narrow_count_; }
  /// @brief Number of free cells.
  /// @return The count.
  [[nodiscard]] std::size_t free_count() const noexcept { return free_cells_.size(); }
  /// @brief The free cells' indices, ascending.
  /// @return The indices.
  [[nodiscard]] const std::vector<std::int32_t>& free_cells() const noexcept { return free_cells_; }
  /// @brief The narrow cells' indices, ascending.
  /// @return The indices.
  [[nodiscard]] std::vector<std::int32_t> narrow_cells() const {
    std::vector<std::int32_t> out;
    for (std::size_t i = 0; i < cells(); ++i) {
      if (narrow_[i] != 0) out.push_back(static_cast<std::int32_t>(i));
    }
    return out;
  }
  /// @brief The placements of the start component (where robots start), ascending ids.
  /// @return Placement ids.
  [[nodiscard]] const std::vector<std::int32_t>& start_placements() const noexcept { return start_; }
  /// @brief The start component's placements of one shape (where a robot fixed in it starts).
  /// @param shape Shape index.
  /// @return Placement ids, ascending.
  [[nodiscard]] const std::vector<std::int32_t>& start_placements(std::size_t shape) const {
    return start_by_shape_.at(shape);
  }
  /// @brief Whether a placement belongs to the start component.
  /// @param id Placement id.
  /// @return true if robots can start there.
  [[nodiscard]] bool in_start_component(std::size_t id) const noexcept { return in_start_[id] != 0; }

  /// @brief The view of the static map alone (models MapView): a placement fits where all
  /// its modules are on free cells, a workspace is clear where all its cells are.
  struct StaticView {
    const MapData* map;  ///< the map
    /// @brief Whether a placement is legal on the static map.
    /// @param shape Shape index.
    /// @param anchor Any cell.
    /// @return placement_legal().
    [[nodiscard]] bool fits(std::size_t shape, Cell anchor) const noexcept { return map->placement_legal(shape, anchor); }
    /// @brief Whether a workspace is free of static obstacles.
    /// @param transition Transition index.
    /// @param anchor The robot's anchor.
    /// @return workspace_free().
    [[nodiscard]] bool clear(std::size_t transition, Cell anchor) const noexcept {
      return map->workspace_free(transition, anchor);
    }
  };
  /// @brief The static map as a MapView (for the configuration graph of the analysis).
  /// @return A view that refers to this map.
  [[nodiscard]] StaticView static_view() const noexcept { return StaticView{this}; }

  /// @brief The checker's figures (spec section 8).
  /// @return The report.
  [[nodiscard]] MapReport report() const {
    MapReport r;
    r.width = width();
    r.height = height();
    r.free = free_count();
    r.coverable = coverable_count_;
    r.narrow = narrow_count_;
    r.uncoverable = r.free - r.coverable;
    r.obstacle_density = 100.0 * static_cast<double>(cells() - r.free) / static_cast<double>(cells());
    for (const Shape& s : shapes_.shapes()) r.shape_names.push_back(s.name);
    r.fixed_coverage = fixed_coverage_;
    r.only_by_shape = only_by_shape_;
    r.fixed_team_coverage = fixed_team_coverage_;
    r.reconfigurable_coverage = r.free == 0 ? 0.0 : 100.0 * static_cast<double>(r.coverable) / static_cast<double>(r.free);
    return r;
  }

 private:
  static std::uint64_t next_serial() noexcept {
    static std::atomic<std::uint64_t> counter{0};
    return ++counter;
  }

  void build_tables() {
    const std::size_t n = cells();
    const std::size_t shapes = shapes_.size();
    const std::size_t m = modules();
    const int w = width();
    placement_ok_.assign(shapes * n, 0);
    footprint_delta_.resize(shapes * m);
    for (std::size_t s = 0; s < shapes; ++s) {
      const auto& fp = shapes_.shape(s).footprint;
      for (std::size_t k = 0; k < m; ++k) footprint_delta_[s * m + k] = fp[k].y * w + fp[k].x;
      for (std::size_t i = 0; i < n; ++i) {
        const Cell a = grid_.cell(i);
        bool ok = true;
        for (const Cell off : fp) ok = ok && grid_.free(a + off);
        placement_ok_[s * n + i] = ok ? 1 : 0;
      }
    }
    const auto& transitions = shapes_.transitions();
    workspace_ok_.assign(transitions.size() * n, 0);
    workspace_delta_.resize(transitions.size());
    for (std::size_t t = 0; t < transitions.size(); ++t) {
      for (const Cell c : transitions[t].workspace) workspace_delta_[t].push_back(c.y * w + c.x);
      for (std::size_t i = 0; i < n; ++i) {
        const Cell a = grid_.cell(i);
        bool ok = true;
        for (const Cell c : transitions[t].workspace) ok = ok && grid_.free(a + c);
        workspace_ok_[t * n + i] = ok ? 1 : 0;
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!grid_.blocked(i)) free_cells_.push_back(static_cast<std::int32_t>(i));
    }
  }

  // Successors of a legal placement in the configuration graph; calls f(id) for each.
  template <class F>
  void for_each_successor(std::size_t id, bool with_transitions, F&& f) const {
    const std::size_t n = cells();
    for_each_step(shapes_, id / n, grid_.cell(id % n), with_transitions, static_view(),
                  [&](const Step& step) { f(placement(step.shape, step.anchor)); });
  }

  // Strongly connected components (iterative Tarjan); returns the component of each
  // placement (-1 for illegal ones) and the number of components.
  std::pair<std::vector<std::int32_t>, std::int32_t> strong_components() const {
    const std::size_t total = placement_ok_.size();
    std::vector<std::int32_t> index(total, -1);
    std::vector<std::int32_t> low(total, 0);
    std::vector<std::int32_t> comp(total, -1);
    std::vector<std::uint8_t> on_stack(total, 0);
    std::vector<std::int32_t> stack;
    struct Frame {
      std::size_t node;
      std::vector<std::size_t> succ;
      std::size_t next;
    };
    std::vector<Frame> frames;
    std::int32_t counter = 0;
    std::int32_t components = 0;
    for (std::size_t root = 0; root < total; ++root) {
      if (placement_ok_[root] == 0 || index[root] >= 0) continue;
      const auto open = [&](std::size_t v) {
        index[v] = low[v] = counter++;
        stack.push_back(static_cast<std::int32_t>(v));
        on_stack[v] = 1;
        Frame fr{v, {}, 0};
        for_each_successor(v, true, [&](std::size_t u) { fr.succ.push_back(u); });
        frames.push_back(std::move(fr));
      };
      open(root);
      while (!frames.empty()) {
        Frame& fr = frames.back();
        if (fr.next < fr.succ.size()) {
          const std::size_t u = fr.succ[fr.next++];
          if (index[u] < 0) {
            open(u);
          } else if (on_stack[u] != 0) {
            low[fr.node] = std::min(low[fr.node], index[u]);
          }
          continue;
        }
        const std::size_t v = fr.node;
        if (low[v] == index[v]) {
          for (;;) {
            const auto u = static_cast<std::size_t>(stack.back());
            stack.pop_back();
            on_stack[u] = 0;
            comp[u] = components;
            if (u == v) break;
          }
          ++components;
        }
        frames.pop_back();
        if (!frames.empty()) low[frames.back().node] = std::min(low[frames.back().node], low[v]);
      }
    }
    return {std::move(comp), components};
  }

  void find_start_component() {
    const std::size_t n = cells();
    const std::size_t m = modules();
    auto [comp, count] = strong_components();
    // Coverable cells per component: count each cell once per component.
    std::vector<std::vector<std::size_t>> members(static_cast<std::size_t>(count));
    for (std::size_t id = 0; id < comp.size(); ++id) {
      if (comp[id] >= 0) members[static_cast<std::size_t>(comp[id])].push_back(id);
    }
    std::vector<std::int32_t> stamp(n, -1);
    std::size_t best_cells = 0;
    std::size_t best_first = comp.size();
    std::int32_t best = -1;
    for (std::int32_t c = 0; c < count; ++c) {
      std::size_t covered = 0;
      const auto& ids = members[static_cast<std::size_t>(c)];
      for (std::size_t id : ids) {
        const std::size_t s = id / n;
        const auto anchor = static_cast<std::int32_t>(id % n);
        for (std::size_t k = 0; k < m; ++k) {
          const auto cell = static_cast<std::size_t>(anchor + footprint_delta_[s * m + k]);
          if (stamp[cell] != c) {
            stamp[cell] = c;
            ++covered;
          }
        }
      }
      const std::size_t first = ids.front();  // members are ascending
      if (covered > best_cells || (covered == best_cells && first < best_first)) {
        best_cells = covered;
        best_first = first;
        best = c;
      }
    }
    coverable_.assign(n, 0);
    narrow_.assign(n, 0);
    in_start_.assign(comp.size(), 0);
    start_by_shape_.assign(shapes_.size(), {});
    if (best < 0) return;  // no legal placement at all
    std::vector<std::uint8_t> base_covers(n, 0);
    constexpr std::int32_t no_shape = -1;
    constexpr std::int32_t several_shapes = -2;
    std::vector<std::int32_t> covering_shape(n, no_shape);  // the one shape whose placements cover the cell
    for (std::size_t id : members[static_cast<std::size_t>(best)]) {
      const std::size_t s = id / n;
      const auto anchor = static_cast<std::int32_t>(id % n);
      in_start_[id] = 1;
      start_.push_back(static_cast<std::int32_t>(id));
      start_by_shape_[s].push_back(static_cast<std::int32_t>(id));
      for (std::size_t k = 0; k < m; ++k) {
        const auto cell = static_cast<std::size_t>(anchor + footprint_delta_[s * m + k]);
        coverable_[cell] = 1;
        std::int32_t& who = covering_shape[cell];
        who = who == no_shape || who == static_cast<std::int32_t>(s) ? static_cast<std::int32_t>(s) : several_shapes;
        if (s == 0) base_covers[cell] = 1;
      }
    }
    only_by_shape_.assign(shapes_.size(), 0);
    for (const std::int32_t who : covering_shape) {
      if (who >= 0) ++only_by_shape_[static_cast<std::size_t>(who)];
    }
    for (std::size_t i = 0; i < n; ++i) {
      coverable_count_ += coverable_[i];
      narrow_[i] = (coverable_[i] != 0 && base_covers[i] == 0) ? 1 : 0;
      narrow_count_ += narrow_[i];
    }
  }

  // Components of one shape's placements under moves alone (moves are reversible, so these
  // are ordinary connected components); for each, the coverable cells it covers.
  void find_fixed_components() {
    const std::size_t n = cells();
    const std::size_t m = modules();
    const std::size_t words = (n + 63) / 64;
    fixed_coverage_.assign(shapes_.size(), 0.0);
    std::vector<std::vector<std::pair<std::size_t, std::vector<std::uint64_t>>>> per_shape(shapes_.size());
    std::vector<std::uint8_t> seen(placement_ok_.size(), 0);
    std::vector<std::size_t> queue;
    for (std::size_t s = 0; s < shapes_.size(); ++s) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t root = s * n + i;
        if (placement_ok_[root] == 0 || seen[root] != 0) continue;
        std::vector<std::uint64_t> bits(words, 0);
        std::size_t count = 0;
        queue.assign(1, root);
        seen[root] = 1;
        for (std::size_t q = 0; q < queue.size(); ++q) {
          const std::size_t id = queue[q];
          const auto anchor = static_cast<std::int32_t>(id % n);
          for (std::size_t k = 0; k < m; ++k) {
            const auto cell = static_cast<std::size_t>(anchor + footprint_delta_[s * m + k]);
            const std::uint64_t bit = std::uint64_t{1} << (cell % 64);
            if (coverable_[cell] != 0 && (bits[cell / 64] & bit) == 0) {
              bits[cell / 64] |= bit;
              ++count;
            }
          }
          for_each_successor(id, false, [&](std::size_t u) {
            if (seen[u] == 0) {
              seen[u] = 1;
              queue.push_back(u);
            }
          });
        }
        if (count > 0) per_shape[s].emplace_back(count, std::move(bits));
      }
      auto& comps = per_shape[s];
      std::stable_sort(comps.begin(), comps.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      if (comps.size() > max_team_components) comps.resize(max_team_components);
      if (!comps.empty() && coverable_count_ > 0) {
        fixed_coverage_[s] = 100.0 * static_cast<double>(comps.front().first) / static_cast<double>(coverable_count_);
      }
    }
    // Branch and bound over one component per shape; the bound is the union so far plus the
    // largest component of every remaining shape.
    std::size_t best = 0;
    std::vector<std::uint64_t> start(words, 0);
    const auto popcount = [](const std::vector<std::uint64_t>& v) {
      std::size_t c = 0;
      for (std::uint64_t x : v) c += static_cast<std::size_t>(__builtin_popcountll(x));
      return c;
    };
    std::vector<std::size_t> rest(shapes_.size() + 1, 0);
    for (std::size_t s = shapes_.size(); s-- > 0;) rest[s] = rest[s + 1] + (per_shape[s].empty() ? 0 : per_shape[s].front().first);
    const auto search = [&](auto& self, std::size_t s, const std::vector<std::uint64_t>& sofar, std::size_t have) -> void {
      if (s == shapes_.size()) {
        best = std::max(best, have);
        return;
      }
      if (have + rest[s] <= best) return;
      if (per_shape[s].empty()) {
        self(self, s + 1, sofar, have);
        return;
      }
      std::vector<std::uint64_t> next(words);
      for (const auto& [count, bits] : per_shape[s]) {
        if (have + count + rest[s + 1] <= best) break;  // sorted by size: no later one does better
        for (std::size_t k = 0; k < words; ++k) next[k] = sofar[k] | bits[k];
        self(self, s + 1, next, popcount(next));
      }
    };
    search(search, 0, start, 0);
    fixed_team_coverage_ =
        coverable_count_ == 0 ? 0.0 : 100.0 * static_cast<double>(best) / static_cast<double>(coverable_count_);
  }

  Grid grid_;
  ShapeSet shapes_;
  std::uint64_t serial_;
  std::vector<std::uint8_t> placement_ok_;
  std::vector<std::int32_t> footprint_delta_;
  std::vector<std::uint8_t> workspace_ok_;
  std::vector<std::vector<std::int32_t>> workspace_delta_;
  std::vector<std::int32_t> free_cells_;
  std::vector<std::uint8_t> coverable_;
  std::vector<std::uint8_t> narrow_;
  std::vector<std::uint8_t> in_start_;
  std::vector<std::int32_t> start_;
  std::vector<std::vector<std::int32_t>> start_by_shape_;
  std::size_t coverable_count_ = 0;
  std::size_t narrow_count_ = 0;
  std::vector<double> fixed_coverage_;
  std::vector<std::size_t> only_by_shape_;
  double fixed_team_coverage_ = 0.0;
};

}  // namespace decpomdp::smorphi
