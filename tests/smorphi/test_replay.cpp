// Traces replay exactly: episodes played by the random and the greedy planner are written as
// JSON Lines, read back, and every step's legality, coverage and rewards are recomputed
// from the spec's rules by the independent code below (its own hinge rotation, workspace
// check and resolution), not by the world's. The shapes are the data the trace's header
// declares (the paper's O/I set when it declares none, whose footprints and workspace
// test_rules.cpp holds against the spec).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/smorphi/evaluate.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/replay.hpp>
#include <decpomdp/smorphi/shape_file.hpp>
#include <decpomdp/smorphi/trace.hpp>
#include <decpomdp/smorphi/world.hpp>

namespace sm = decpomdp::smorphi;

namespace {

using C = std::pair<int, int>;  // (x, y)

// ---- The spec, written out again.
const std::array<C, 4> moves{{{0, -1}, {0, 1}, {-1, 0}, {1, 0}}};

// The cell a module lands on when it turns by quarter_turns x 90 degrees (+: clockwise on
// screen, y down) about the grid point `hinge`: its centre turns about the hinge.
C turned(C cell, C hinge, int quarter_turns) {
  double x = cell.first + 0.5 - hinge.first;
  double y = cell.second + 0.5 - hinge.second;
  for (int k = 0; k < ((quarter_turns % 4) + 4) % 4; ++k) {
    const double nx = -y;
    y = x;
    x = nx;
  }
  return {static_cast<int>(std::floor(hinge.first + x)), static_cast<int>(std::floor(hinge.second + y))};
}

struct Replayer {
  const sm::Trace& trace;
  std::vector<bool> fixed;  // robots whose shape is fixed (the trace does not say)

  [[nodiscard]] bool free(C c) const {
    return c.first >= 0 && c.second >= 0 && c.first < trace.width && c.second < trace.height &&
           trace.rows[static_cast<std::size_t>(c.second)][static_cast<std::size_t>(c.first)] == '.';
  }

  static std::vector<C> cells_of(const sm::TraceRobot& r) {
    std::vector<C> out;
    for (const sm::Cell c : r.cells) out.emplace_back(c.x, c.y);
    return out;
  }

  [[nodiscard]] std::vector<C> place(const std::string& shape, C anchor) const {
    const auto index = trace.shapes.find(shape);
    REQUIRE(index);
    std::vector<C> out;
    for (const sm::Cell d : trace.shapes.shape(*index).footprint) out.emplace_back(anchor.first + d.x, anchor.second + d.y);
    return out;
  }

  static bool meet(const std::vector<C>& a, const std::vector<C>& b) {
    return std::any_of(a.begin(), a.end(), [&](C c) { return std::find(b.begin(), b.end(), c) != b.end(); });
  }

  // Spec section 3. Returns each robot's legality and its cells after the step.
  [[nodiscard]] std::vector<bool> resolve(const sm::TraceFrame& before, const std::vector<int>& actions,
                                          std::vector<std::vector<C>>& proposed, std::vector<std::string>& shapes,
                                          std::vector<std::vector<C>>& spaces) const {
    const std::size_t n = before.robots.size();
    std::vector<std::vector<C>> now(n);
    for (std::size_t r = 0; r < n; ++r) now[r] = cells_of(before.robots[r]);
    std::set<C> dynamic;
    for (const sm::Cell c : before.dynamic) dynamic.insert({c.x, c.y});
    proposed.assign(n, {});
    shapes.assign(n, "");
    spaces.assign(n, {});
    std::vector<bool> ok(n, false);
    for (std::size_t r = 0; r < n; ++r) {
      const C anchor = now[r][0];
      const std::string& shape = before.robots[r].shape;
      const int a = actions[r];
      if (a < 4) {
        shapes[r] = shape;
        proposed[r] = place(shape, {anchor.first + moves[static_cast<std::size_t>(a)].first,
                                    anchor.second + moves[static_cast<std::size_t>(a)].second});
      } else {
        const auto& out = trace.shapes.transitions_from(*trace.shapes.find(shape));
        const auto slot = static_cast<std::size_t>(a - 4);
        if (fixed[r] || slot >= out.size()) {
          shapes[r] = shape;
          proposed[r] = now[r];
          continue;  // ok[r] stays false: a fixed robot cannot reconfigure, nor a shape without that transition
        }
        const sm::Transition& turn = trace.shapes.transitions()[out[slot]];
        shapes[r] = trace.shapes.shape(turn.to).name;
        proposed[r] = now[r];
        const C hinge{anchor.first + turn.hinge.x, anchor.second + turn.hinge.y};
        for (const std::size_t m : turn.moving) proposed[r][m] = turned(now[r][m], hinge, turn.quarter_turns);
        CHECK(proposed[r] == place(shapes[r], proposed[r][0]));  // the turned modules form the new shape
        for (const sm::Cell w : turn.workspace) spaces[r].emplace_back(anchor.first + w.x, anchor.second + w.y);
      }
      ok[r] = std::all_of(proposed[r].begin(), proposed[r].end(), [&](C c) { return free(c) && dynamic.count(c) == 0; });
      for (const C& w : spaces[r]) {
        if (!free(w) || dynamic.count(w) != 0) ok[r] = false;
        for (std::size_t q = 0; q < n; ++q) {
          if (q != r && std::find(now[q].begin(), now[q].end(), w) != now[q].end()) ok[r] = false;
        }
      }
    }
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<bool> reject(n, false);
      for (std::size_t r = 0; r < n; ++r) {
        if (!ok[r]) continue;
        for (std::size_t q = 0; q < n; ++q) {
          if (q == r) continue;
          const std::vector<C>& other = ok[q] ? proposed[q] : now[q];
          if (meet(proposed[r], other)) reject[r] = true;
          if (meet(spaces[r], other)) reject[r] = true;
        }
      }
      for (std::size_t r = 0; r < n; ++r) {
        if (reject[r]) {
          ok[r] = false;
          changed = true;
        }
      }
    }
    for (std::size_t r = 0; r < n; ++r) {
      if (!ok[r]) {
        proposed[r] = now[r];
        shapes[r] = before.robots[r].shape;
      }
    }
    return ok;
  }

  void run() const {
    const std::size_t n = trace.agents;
    // Coverable cells: every free cell (the shipped maps have no uncoverable ones); narrow:
    // free cells no legal O placement covers.
    std::size_t free_cells = 0;
    std::set<C> narrow;
    for (int y = 0; y < trace.height; ++y) {
      for (int x = 0; x < trace.width; ++x) {
        if (!free({x, y})) continue;
        ++free_cells;
        bool in_o = false;
        for (const C& a : std::array<C, 4>{{{x, y}, {x - 1, y}, {x, y - 1}, {x - 1, y - 1}}}) {
          const auto cells = place("O", a);
          in_o = in_o || std::all_of(cells.begin(), cells.end(), [&](C c) { return free(c); });
        }
        if (!in_o) narrow.insert({x, y});
      }
    }
    REQUIRE(trace.coverable == free_cells);
    std::set<C> narrow_header;
    for (const sm::Cell c : trace.narrow) narrow_header.insert({c.x, c.y});
    REQUIRE(narrow_header == narrow);

    std::set<C> covered;
    for (const auto& r : trace.reset.robots) {
      REQUIRE(r.cells.size() == trace.shapes.module_count());
      const auto cells = cells_of(r);
      CHECK(cells == place(r.shape, cells[0]));
      covered.insert(cells.begin(), cells.end());
    }
    CHECK(trace.reset.covered == covered.size());
    const double total = static_cast<double>(free_cells);
    const int t0 = 200 + 50 * (static_cast<int>(n) - 2);
    double episode_return = 0.0;
    const sm::TraceFrame* before = &trace.reset;
    bool complete = false;
    for (const sm::TraceFrame& step : trace.steps) {
      INFO("step " << step.t);
      REQUIRE_FALSE(complete);
      std::vector<std::vector<C>> after;
      std::vector<std::string> shapes;
      std::vector<std::vector<C>> spaces;
      const std::vector<bool> legal = resolve(*before, step.actions, after, shapes, spaces);
      CHECK(legal == step.legal);
      const std::size_t covered_before = covered.size();
      std::vector<double> rewards(n, 0.0);
      for (std::size_t r = 0; r < n; ++r) {
        CHECK(step.robots[r].shape == shapes[r]);
        CHECK(cells_of(step.robots[r]) == after[r]);
        if (!legal[r]) rewards[r] -= 2.0;
        const auto old = cells_of(before->robots[r]);
        for (std::size_t k = 0; k < old.size(); ++k) {
          if (after[r][k] == old[k]) continue;
          if (covered.count(after[r][k]) != 0) {
            rewards[r] -= 0.5;
          } else {
            rewards[r] += narrow.count(after[r][k]) != 0 ? 30.0 : 10.0;
          }
        }
      }
      for (std::size_t r = 0; r < n; ++r) covered.insert(after[r].begin(), after[r].end());
      CHECK(step.covered == covered.size());
      CHECK(step.coverage == Approx(100.0 * static_cast<double>(covered.size()) / total).epsilon(1e-12));

      // Dynamic obstacles: each stays, steps onto a free empty cell, or (from the edge) reappears.
      std::set<C> robot_cells;
      for (const auto& cells : after) robot_cells.insert(cells.begin(), cells.end());
      REQUIRE(step.dynamic.size() == before->dynamic.size());
      std::set<C> seen;
      for (std::size_t k = 0; k < step.dynamic.size(); ++k) {
        const C from{before->dynamic[k].x, before->dynamic[k].y};
        const C to{step.dynamic[k].x, step.dynamic[k].y};
        CHECK(free(to));
        CHECK(robot_cells.count(to) == 0);
        CHECK(seen.insert(to).second);
        const int dist = std::abs(from.first - to.first) + std::abs(from.second - to.second);
        if (dist > 1) {
          const bool edge =
              from.first == 0 || from.second == 0 || from.first == trace.width - 1 || from.second == trace.height - 1;
          CHECK(edge);
        }
      }
      // Vicinity: a dynamic obstacle at Chebyshev distance 1 of the footprint after the step.
      for (std::size_t r = 0; r < n; ++r) {
        bool near = false;
        for (const sm::Cell d : step.dynamic) {
          for (const C& c : after[r]) near = near || (std::max(std::abs(c.first - d.x), std::abs(c.second - d.y)) == 1);
        }
        if (near) rewards[r] -= 0.5;
      }
      // Sparse terms, shared by every robot.
      double shared = 0.0;
      const auto crossed = [&](int p) {
        return 100.0 * static_cast<double>(covered_before) < p * total && p * total <= 100.0 * static_cast<double>(covered.size());
      };
      for (const int p : {25, 50, 60, 70, 80, 90}) shared += crossed(p) ? 40.0 : 0.0;
      for (const int p : {95, 96, 97, 98, 99}) shared += crossed(p) ? 80.0 : 0.0;
      complete = covered.size() == free_cells;
      if (complete) {
        shared += 200.0;
        const int t = step.t;
        shared += t < t0 ? 200.0 : t < t0 + 200 ? 150.0 : t < t0 + 400 ? 100.0 : t < t0 + 600 ? 50.0 : 0.0;
      }
      const bool truncated = !complete && step.t >= trace.max_steps;
      if (truncated) shared -= 200.0;
      for (std::size_t r = 0; r < n; ++r) {
        CHECK(step.rewards[r] == Approx(rewards[r] + shared).margin(1e-6));
        episode_return += rewards[r] + shared;
      }
      before = &step;
    }
    CHECK(trace.end_steps == static_cast<int>(trace.steps.size()));
    CHECK(trace.terminated == complete);
    CHECK(trace.truncated == (!complete && trace.end_steps == trace.max_steps));
    CHECK(trace.total_return == Approx(episode_return).margin(1e-6));
    CHECK(trace.end_coverage == Approx(100.0 * static_cast<double>(covered.size()) / total));
  }
};

const std::filesystem::path maps_dir = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps";

// Plays episodes with a controller, writes each one's trace to a file, reads it back and
// replays it; returns how many steps were replayed.
std::size_t play_and_replay(const std::string& map_name, std::size_t robots, sm::Controller& controller,
                            std::uint64_t seed, std::size_t episodes, std::optional<int> max_steps,
                            std::vector<sm::RobotOptions> fixed = {},
                            const sm::ShapeSet& shapes = sm::ShapeSet::smorphi()) {
  auto map = std::make_shared<const sm::MapData>(sm::load_map(maps_dir / map_name), shapes);
  sm::WorldConfig config;
  config.robots = robots;
  config.max_steps = max_steps;
  config.robot_options = std::move(fixed);
  sm::World world = sm::make_world(map, config);
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string stem = "smorphi_replay_" + std::to_string(::getpid()) + "_" + controller.name();
  std::size_t steps = 0;
  for (std::size_t e = 0; e < episodes; ++e) {
    const std::filesystem::path file = dir / (stem + "_" + std::to_string(e) + ".jsonl");
    {
      std::ofstream out(file);
      REQUIRE(out);
      sm::TraceWriter writer(out);
      (void)sm::run_episode(world, controller, sm::episode_seed(seed, e), sm::controller_seed(seed, e), &writer);
    }
    const sm::Trace trace = sm::load_trace(file);
    std::ostringstream played, written;
    played << std::ifstream(file).rdbuf();
    sm::write_trace(written, trace);
    std::filesystem::remove(file);
    INFO(map_name << " episode " << e << " (" << controller.name() << ")");
    CHECK(written.str() == played.str());  // a loaded trace writes back as the episode wrote it
    CHECK(trace.agents == robots);
    CHECK(trace.seed == sm::episode_seed(seed, e));
    CHECK(trace.shapes == shapes);
    std::vector<bool> is_fixed(robots, false);
    for (std::size_t r = 0; r < config.robot_options.size(); ++r) is_fixed[r] = config.robot_options[r].fixed_shape.has_value();
    Replayer{trace, is_fixed}.run();
    steps += trace.steps.size();
  }
  return steps;
}

}  // namespace

TEST_CASE("Random episodes replay exactly from their traces", "[smorphi][replay]") {
  sm::RandomController random;
  CHECK(play_and_replay("train/13_1.map", 2, random, 1, 2, 300) == 600);
  CHECK(play_and_replay("train/16_2.map", 3, random, 2, 1, 300) == 300);
  CHECK(play_and_replay("compare/13_2.map", 2, random, 3, 1, 300, {sm::RobotOptions{"I"}, sm::RobotOptions{"O"}}) ==
        300);
}

TEST_CASE("Greedy episodes replay exactly from their traces", "[smorphi][replay]") {
  sm::GreedyController greedy;
  CHECK(play_and_replay("train/13_3.map", 2, greedy, 4, 2, std::nullopt) > 0);
  CHECK(play_and_replay("test/18_1.map", 4, greedy, 5, 1, std::nullopt) > 0);
  CHECK(play_and_replay("train/20_2.map", 5, greedy, 6, 1, std::nullopt) > 0);
}

TEST_CASE("Episodes of the seven tetromino shapes replay exactly from their traces", "[smorphi][replay][shapes]") {
  const sm::ShapeSet tetrominoes =
      sm::load_shape_set(std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/shapes/tetrominoes.json");
  sm::RandomController random;
  CHECK(play_and_replay("train/13_1.map", 2, random, 7, 2, 300, {}, tetrominoes) == 600);
  CHECK(play_and_replay("train/16_2.map", 3, random, 8, 1, 300, {sm::RobotOptions{"T"}, {}, sm::RobotOptions{"S"}},
                        tetrominoes) == 300);
  sm::GreedyController greedy;
  CHECK(play_and_replay("train/13_3.map", 2, greedy, 9, 1, std::nullopt, {}, tetrominoes) > 0);
  CHECK(play_and_replay("train/20_2.map", 5, greedy, 10, 1, std::nullopt, {}, tetrominoes) > 0);
}

namespace {

// The reader's error for a trace text, or empty if it reads.
std::string trace_error(const std::string& text) {
  std::istringstream in(text);
  try {
    (void)sm::parse_trace(in, "t.jsonl");
  } catch (const sm::TraceError& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST_CASE("A malformed trace is refused with its file and line", "[smorphi][replay]") {
  const auto error_of = trace_error;
  CHECK(error_of("").rfind("t.jsonl:1: the trace ends before its 'end' line", 0) == 0);
  CHECK(error_of("{\"type\":\"reset\"}\n").rfind("t.jsonl:1: the first line must be the header", 0) == 0);
  CHECK(error_of("not json\n").rfind("t.jsonl:1: not valid JSON", 0) == 0);
  CHECK(error_of("{\"type\":\"header\",\"format\":\"other\"}\n").rfind("t.jsonl:1: unknown trace format", 0) == 0);
}

TEST_CASE("A trace's numbers, cells and end line are checked against its header", "[smorphi][replay]") {
  const std::string header = std::string("{\"type\":\"header\",\"format\":\"") + sm::trace_format +
                             "\",\"width\":3,\"height\":2,\"rows\":[\"...\",\"..@\"],\"agents\":1,\"seed\":7,"
                             "\"max_steps\":10,\"coverable\":5,\"narrow\":[]}";
  const std::string reset =
      R"({"type":"reset","robots":[{"shape":"O","cells":[[0,0],[1,0],[1,1],[0,1]]}],"dynamic":[],"covered":1,"coverage":20})";
  const std::string step =
      R"({"type":"step","t":1,"actions":[2],"legal":[true],"rewards":[1.5],"robots":[{"shape":"O","cells":[[1,0],[2,0],[2,1],[1,1]]}],"dynamic":[[0,1]],"covered":2,"coverage":40})";
  const std::string end = R"({"type":"end","steps":1,"coverage":40,"terminated":false,"truncated":true,"return":1.5})";
  const auto error_of = [&](const std::string& from, const std::string& to) {
    std::string text = header + "\n" + reset + "\n" + step + "\n" + end + "\n";
    if (!from.empty()) {
      const std::size_t at = text.find(from);
      REQUIRE(at != std::string::npos);
      text.replace(at, from.size(), to);
    }
    return trace_error(text);
  };
  REQUIRE(error_of("", "").empty());
  CHECK(error_of("\"width\":3", "\"width\":1e30") == "t.jsonl:1: 'width' must be a whole number from 1 to 1024, found 1e+30");
  CHECK(error_of("\"width\":3", "\"width\":13.9").rfind("t.jsonl:1: 'width' must be a whole number", 0) == 0);
  CHECK(error_of("\"agents\":1", "\"agents\":-1").rfind("t.jsonl:1: 'agents' must be a whole number from 1 to 64", 0) == 0);
  CHECK(error_of("\"coverable\":5", "\"coverable\":7") == "t.jsonl:1: 'coverable' must be a whole number from 0 to 6, found 7");
  CHECK(error_of("\"covered\":1", "\"covered\":-1") == "t.jsonl:2: 'covered' must be a whole number from 0 to 5, found -1");
  CHECK(error_of("\"coverage\":20", "\"coverage\":120") == "t.jsonl:2: 'coverage' must be a percentage from 0 to 100");
  CHECK(error_of("[[0,0],[1,0],[1,1]", "[[3,0],[1,0],[1,1]") == "t.jsonl:2: cell [3,0] lies off the 3x2 map");
  CHECK(error_of("\"shape\":\"O\"", "\"shape\":\"T\"") == "t.jsonl:2: a robot's shape 'T' is not one of the trace's shapes");
  CHECK(error_of("[[0,0],[1,0],[1,1],[0,1]]", "[[0,0],[1,0]]") == "t.jsonl:2: a robot must list its 4 module cells");
  CHECK(error_of("[[0,1]]", "[[0,-1]]") == "t.jsonl:3: cell [0,-1] lies off the 3x2 map");
  CHECK(error_of("\"actions\":[2]", "\"actions\":[-2]").rfind("t.jsonl:3: an action must be a whole number", 0) == 0);
  CHECK(error_of("\"steps\":1", "\"steps\":2") == "t.jsonl:4: the end line says 2 steps, the trace has 1");
  CHECK(error_of("\"steps\":1,\"coverage\":40", "\"steps\":1,\"coverage\":60").rfind(
            "t.jsonl:4: the end line's coverage 60", 0) == 0);
}

namespace {

// An episode of the team following its next-step plans on a test map, as a trace, and the
// world it was played in.
struct PlannedEpisode {
  sm::WorldConfig config;
  std::shared_ptr<const sm::MapData> map;
  sm::Trace trace;
};

PlannedEpisode planned_episode() {
  PlannedEpisode e;
  e.config.robots = 2;
  e.config.next_step = e.config.share_shapes = e.config.give_way = e.config.make_way = true;
  e.config.mask = sm::MaskMode::knowledge;
  e.map = std::make_shared<const sm::MapData>(sm::load_map(maps_dir / "test/13_2.map"), sm::ShapeSet::smorphi());
  sm::World world = sm::make_world(e.map, e.config);
  sm::PlanFollower follower;
  std::stringstream text;
  sm::TraceWriter writer(text);
  (void)sm::run_episode(world, follower, 11, 12, &writer);
  e.trace = sm::parse_trace(text, "t.jsonl");
  return e;
}

}  // namespace

TEST_CASE("A trace plays again in its world, each robot observing what it observed then", "[smorphi][replay]") {
  const PlannedEpisode e = planned_episode();
  sm::World world = sm::make_world(e.map, e.config);
  const std::size_t size = world.observation_size();
  const std::size_t width = world.max_action_count();
  std::size_t steps = 0;
  std::size_t planned = 0;
  sm::replay_trace(e.trace, "t.jsonl", world, [&](const sm::WorldState& s, std::span<const float> obs, const sm::TraceFrame& step) {
    CHECK(s.t == step.t - 1);
    for (std::size_t r = 0; r < s.robots(); ++r) {
      const auto one_hot = obs.subspan(r * size + size - width, width);
      const auto plan = world.observation_model().planned_action(s, r);
      for (std::size_t a = 0; a < width; ++a) CHECK(one_hot[a] == (plan && *plan == static_cast<int>(a) ? 1.0f : 0.0f));
      if (plan) {
        CHECK(step.actions[r] == *plan);  // the team followed the plans it observed
        ++planned;
      }
    }
    ++steps;
  });
  CHECK(steps == e.trace.steps.size());
  CHECK(planned > steps);
}

TEST_CASE("A trace played in another world is refused at the first line it parts from", "[smorphi][replay]") {
  PlannedEpisode e = planned_episode();
  const auto error_in = [&](sm::WorldConfig config, const sm::Trace& trace) {
    sm::World world = sm::make_world(e.map, config);
    try {
      sm::replay_trace(trace, "t.jsonl", world, [](const sm::WorldState&, std::span<const float>, const sm::TraceFrame&) {});
    } catch (const sm::TraceError& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  REQUIRE(error_in(e.config, e.trace).empty());
  sm::WorldConfig team = e.config;
  team.robots = 3;
  CHECK(error_in(team, e.trace).rfind("t.jsonl:1: 2 robots in the trace, 3 in the world (the world is not the trace's", 0) == 0);
  sm::WorldConfig obstacles = e.config;
  obstacles.dynamic_obstacles = 0;
  CHECK(error_in(obstacles, e.trace).rfind("t.jsonl:2: the dynamic obstacles differ", 0) == 0);
  // Robot 0 goes the other way at its first legal move: the world parts from the trace there.
  std::size_t i = 0;
  while (i < e.trace.steps.size() && !(e.trace.steps[i].legal[0] && e.trace.steps[i].actions[0] < 4)) ++i;
  REQUIRE(i < e.trace.steps.size());
  int& action = e.trace.steps[i].actions[0];
  action ^= 1;  // up <-> down, left <-> right
  CHECK(error_in(e.config, e.trace).rfind("t.jsonl:" + std::to_string(i + 3) + ": after step " + std::to_string(i + 1) + " robot 0 is ", 0) == 0);
  action = 7;
  CHECK(error_in(e.config, e.trace).rfind("t.jsonl:" + std::to_string(i + 3) + ": action 7 is not one of the world's 5", 0) == 0);
}
