/// @file trace.hpp
/// @brief The episode trace of spec section 9 (JSON Lines, format `smorphi-trace/1`): a
/// writer that observes an episode, a reader that checks and loads a trace file, and
/// write_trace() that writes a loaded trace back.
///
/// Lines, in order: one `header`, one `reset`, one `step` per step, one `end`. Cells are
/// `[x, y]`; robots list their modules in M1..M4 order; `covered` counts covered coverable
/// cells and `coverage` is their percentage; `seed` is the world's reset seed of the
/// episode, `max_steps` is t_s.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/smorphi/evaluate.hpp"
#include "decpomdp/smorphi/grid.hpp"
#include "decpomdp/smorphi/shape_file.hpp"

namespace decpomdp::smorphi {

/// @brief The trace format's name, written in every header.
inline constexpr const char* trace_format = "smorphi-trace/1";

/// @brief A malformed trace; the message names the file and line.
class TraceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// @brief One robot in a trace line.
struct TraceRobot {
  std::string shape;        ///< its shape's name
  std::vector<Cell> cells;  ///< its module cells, M1 first
};

/// @brief A reset or step line of a trace.
struct TraceFrame {
  int t = 0;                         ///< step number (0 for the reset line)
  std::vector<int> actions;          ///< joint action (step lines)
  std::vector<bool> legal;           ///< accepted or not, per robot (step lines)
  std::vector<TraceRobot> robots;    ///< robots after the step
  std::vector<Cell> dynamic;         ///< dynamic obstacles after the step
  std::vector<double> rewards;       ///< per robot (step lines)
  std::size_t covered = 0;           ///< covered coverable cells
  double coverage = 0.0;             ///< coverage (%)
};

/// @brief A whole trace.
struct Trace {
  int width = 0;                   ///< map width
  int height = 0;                  ///< map height
  std::vector<std::string> rows;   ///< map rows (`.` free, `@` blocked)
  std::size_t agents = 0;          ///< N
  std::uint64_t seed = 0;          ///< the reset seed
  int max_steps = 0;               ///< t_s
  std::size_t coverable = 0;       ///< coverable cells
  std::vector<Cell> narrow;        ///< narrow cells
  /// The robots' shapes and transitions: the header's `shapes` (a shape file's contents),
  /// written only where they are not the paper's O/I set, so the spec's traces stay as they are.
  ShapeSet shapes = ShapeSet::smorphi();
  TraceFrame reset;                ///< the reset line
  std::vector<TraceFrame> steps;   ///< the step lines
  int end_steps = 0;               ///< the end line's step count
  double end_coverage = 0.0;       ///< the end line's coverage
  bool terminated = false;         ///< the end line's flag
  bool truncated = false;          ///< the end line's flag
  double total_return = 0.0;       ///< the end line's return
};

namespace detail {

// Keys keep their insertion order, which is the order of the spec's examples.
using trace_json = nlohmann::ordered_json;

inline trace_json header_json(const Trace& trace) {
  trace_json header = trace_json::object();
  header["type"] = "header";
  header["format"] = trace_format;
  header["width"] = trace.width;
  header["height"] = trace.height;
  header["rows"] = trace.rows;
  header["agents"] = trace.agents;
  header["seed"] = trace.seed;
  header["max_steps"] = trace.max_steps;
  header["coverable"] = trace.coverable;
  header["narrow"] = cells_json(trace.narrow);
  if (!(trace.shapes == ShapeSet::smorphi())) header["shapes"] = shape_set_json(trace.shapes);
  return header;
}

// A reset line (step false) or a step line.
inline trace_json frame_json(const TraceFrame& f, bool step) {
  trace_json j = trace_json::object();
  j["type"] = step ? "step" : "reset";
  if (step) {
    j["t"] = f.t;
    j["actions"] = f.actions;
    j["legal"] = f.legal;
  }
  trace_json robots = trace_json::array();
  for (const TraceRobot& r : f.robots) {
    trace_json robot = trace_json::object();
    robot["shape"] = r.shape;
    robot["cells"] = cells_json(r.cells);
    robots.push_back(std::move(robot));
  }
  j["robots"] = std::move(robots);
  j["dynamic"] = cells_json(f.dynamic);
  if (step) j["rewards"] = f.rewards;
  j["covered"] = f.covered;
  j["coverage"] = f.coverage;
  return j;
}

inline trace_json end_json(const Trace& trace) {
  trace_json end = trace_json::object();
  end["type"] = "end";
  end["steps"] = trace.end_steps;
  end["coverage"] = trace.end_coverage;
  end["terminated"] = trace.terminated;
  end["truncated"] = trace.truncated;
  end["return"] = trace.total_return;
  return end;
}

inline void write_line(std::ostream& out, const trace_json& j) { out << j.dump() << '\n'; }

}  // namespace detail

/// @brief Writes a whole trace in the format parse_trace() reads (what it reads, it writes
/// back line for line).
/// @param out The stream.
/// @param trace The trace.
inline void write_trace(std::ostream& out, const Trace& trace) {
  detail::write_line(out, detail::header_json(trace));
  detail::write_line(out, detail::frame_json(trace.reset, false));
  for (const TraceFrame& f : trace.steps) detail::write_line(out, detail::frame_json(f, true));
  detail::write_line(out, detail::end_json(trace));
}

namespace detail {
inline Cell cell_of(const MapData& map, std::int32_t c) { return map.grid().cell(static_cast<std::size_t>(c)); }
}  // namespace detail

/// @brief What a reset or step line holds of a world: the robots, the dynamic obstacles
/// and the coverage (the step's number, actions, legality and rewards left empty).
/// @param world The world.
/// @return The line's frame.
[[nodiscard]] inline TraceFrame trace_frame(const WorldState& world) {
  const MapData& map = *world.map;
  TraceFrame f;
  for (std::size_t r = 0; r < world.robots(); ++r) {
    TraceRobot robot{map.shapes().shape(world.poses[r].shape).name, {}};
    for (std::int32_t c : world.robot_cells(r)) robot.cells.push_back(detail::cell_of(map, c));
    f.robots.push_back(std::move(robot));
  }
  for (std::int32_t c : world.dynamic) f.dynamic.push_back(detail::cell_of(map, c));
  f.covered = world.covered_count;
  f.coverage = world.coverage();
  return f;
}

/// @brief Writes an episode's trace to a stream as it is played, line by line (the lines
/// of write_trace()).
class TraceWriter final : public EpisodeObserver {
 public:
  /// @brief A writer to a stream that must outlive it.
  /// @param out The stream.
  explicit TraceWriter(std::ostream& out) : out_(&out) {}

  /// @brief Writes the header and the reset line.
  /// @param world The world after its reset.
  /// @param seed The reset seed.
  void on_reset(const WorldState& world, std::uint64_t seed) override {
    const MapData& map = *world.map;
    header_ = Trace{};
    header_.width = map.width();
    header_.height = map.height();
    header_.rows = map.grid().rows();
    header_.agents = world.robots();
    header_.seed = seed;
    header_.max_steps = world.max_steps;
    header_.coverable = map.coverable_count();
    header_.shapes = map.shapes();
    for (std::int32_t c : map.narrow_cells()) header_.narrow.push_back(detail::cell_of(map, c));
    detail::write_line(*out_, detail::header_json(header_));
    detail::write_line(*out_, detail::frame_json(trace_frame(world), false));
  }

  /// @brief Writes a step line.
  /// @param world The world after the step.
  /// @param actions The joint action.
  /// @param events What the step recorded.
  /// @param rewards Each robot's reward.
  void on_step(const WorldState& world, std::span<const int> actions, const StepEvents& events,
               std::span<const float> rewards) override {
    TraceFrame f = trace_frame(world);
    f.t = world.t;
    f.actions.assign(actions.begin(), actions.end());
    for (const RobotEvents& e : events.robots) f.legal.push_back(e.legal);
    for (float x : rewards) f.rewards.push_back(static_cast<double>(x));
    detail::write_line(*out_, detail::frame_json(f, true));
  }

  /// @brief Writes the end line.
  /// @param result The episode's summary.
  void on_end(const EpisodeResult& result) override {
    header_.end_steps = result.steps;
    header_.end_coverage = result.coverage;
    header_.terminated = result.terminated;
    header_.truncated = result.truncated;
    header_.total_return = result.total_return;
    detail::write_line(*out_, detail::end_json(header_));
    out_->flush();
  }

 private:
  std::ostream* out_;
  Trace header_;  // the header's and the end line's fields (no frames)
};

/// @brief Largest map side a trace may declare (a bound checked before anything is allocated).
inline constexpr std::uint64_t max_trace_side = 1024;
/// @brief Most robots a trace may hold (the programs' `--agents` limit).
inline constexpr std::uint64_t max_trace_agents = 64;
/// @brief Longest episode a trace may hold.
inline constexpr std::uint64_t max_trace_steps = 10'000'000;
/// @brief Largest action index a trace may hold.
inline constexpr std::uint64_t max_trace_actions = 1'000'000;

namespace detail {

class TraceParser {
 public:
  TraceParser(std::string source, std::size_t line) : source_(std::move(source)), line_(line) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw TraceError(source_ + ":" + std::to_string(line_) + ": " + what);
  }
  const nlohmann::json& field(const nlohmann::json& j, const char* key) const {
    if (!j.contains(key)) fail(std::string("missing key '") + key + "'");
    return j.at(key);
  }
  double number(const nlohmann::json& j, const char* key) const {
    const auto& v = field(j, key);
    if (!v.is_number()) fail(std::string("'") + key + "' must be a number");
    return v.get<double>();
  }
  // A whole number in [lo, hi] (JSON integers only: 13.9 or 1e30 are refused, not cut).
  template <class T>
  T whole_value(const nlohmann::json& v, const std::string& what, std::uint64_t lo, std::uint64_t hi) const {
    const bool negative = v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() < 0;
    if (!v.is_number_integer() || negative || v.get<std::uint64_t>() < lo || v.get<std::uint64_t>() > hi) {
      fail(what + " must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) + ", found " +
           v.dump());
    }
    return static_cast<T>(v.get<std::uint64_t>());
  }
  template <class T>
  T whole(const nlohmann::json& j, const char* key, std::uint64_t lo, std::uint64_t hi) const {
    return whole_value<T>(field(j, key), std::string("'") + key + "'", lo, hi);
  }
  // Cells must lie on the map once its size is known.
  void set_map_size(int width, int height) {
    width_ = width;
    height_ = height;
  }
  bool flag(const nlohmann::json& j, const char* key) const {
    const auto& v = field(j, key);
    if (!v.is_boolean()) fail(std::string("'") + key + "' must be true or false");
    return v.get<bool>();
  }
  Cell cell(const nlohmann::json& v) const {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer()) {
      fail("a cell must be [x, y]");
    }
    const std::int64_t x = v[0].get<std::int64_t>();
    const std::int64_t y = v[1].get<std::int64_t>();
    if (x < 0 || y < 0 || x >= width_ || y >= height_) {
      fail("cell " + v.dump() + " lies off the " + std::to_string(width_) + "x" + std::to_string(height_) + " map");
    }
    return {static_cast<int>(x), static_cast<int>(y)};
  }
  std::vector<Cell> cells(const nlohmann::json& j, const char* key) const {
    const auto& v = field(j, key);
    if (!v.is_array()) fail(std::string("'") + key + "' must be a list of cells");
    std::vector<Cell> out;
    for (const auto& c : v) out.push_back(cell(c));
    return out;
  }
  TraceFrame frame(const nlohmann::json& j, bool step, std::size_t agents, std::size_t coverable,
                   const ShapeSet& shapes) const {
    TraceFrame f;
    if (step) {
      f.t = whole<int>(j, "t", 1, max_trace_steps);
      const auto& actions = field(j, "actions");
      const auto& legal = field(j, "legal");
      const auto& rewards = field(j, "rewards");
      if (!actions.is_array() || actions.size() != agents) fail("'actions' must list one action per agent");
      if (!legal.is_array() || legal.size() != agents) fail("'legal' must list one flag per agent");
      if (!rewards.is_array() || rewards.size() != agents) fail("'rewards' must list one reward per agent");
      for (const auto& a : actions) f.actions.push_back(whole_value<int>(a, "an action", 0, max_trace_actions));
      for (const auto& l : legal) {
        if (!l.is_boolean()) fail("a legal flag must be true or false");
        f.legal.push_back(l.get<bool>());
      }
      for (const auto& r : rewards) {
        if (!r.is_number()) fail("a reward must be a number");
        f.rewards.push_back(r.get<double>());
      }
    }
    const auto& robots = field(j, "robots");
    if (!robots.is_array() || robots.size() != agents) fail("'robots' must list one robot per agent");
    for (const auto& r : robots) {
      TraceRobot robot;
      const auto& shape = field(r, "shape");
      if (!shape.is_string()) fail("a robot's 'shape' must be a string");
      robot.shape = shape.get<std::string>();
      if (!shapes.find(robot.shape)) fail("a robot's shape '" + robot.shape + "' is not one of the trace's shapes");
      robot.cells = cells(r, "cells");
      if (robot.cells.size() != shapes.module_count()) {
        fail("a robot must list its " + std::to_string(shapes.module_count()) + " module cells");
      }
      f.robots.push_back(std::move(robot));
    }
    f.dynamic = cells(j, "dynamic");
    f.covered = whole<std::size_t>(j, "covered", 0, coverable);
    f.coverage = percentage(j, "coverage");
    return f;
  }
  double percentage(const nlohmann::json& j, const char* key) const {
    const double v = number(j, key);
    if (!(v >= 0.0 && v <= 100.0)) fail(std::string("'") + key + "' must be a percentage from 0 to 100");
    return v;
  }

 private:
  std::string source_;
  std::size_t line_;
  std::int64_t width_ = 0;
  std::int64_t height_ = 0;
};

}  // namespace detail

/// @brief Reads a trace from a stream and checks its structure.
/// @param in The stream.
/// @param source The file name for error messages.
/// @return The trace.
/// @throws TraceError naming the line of the first problem.
inline Trace parse_trace(std::istream& in, const std::string& source) {
  Trace trace;
  std::string text;
  std::size_t number = 0;
  enum class Expect { header, reset, step_or_end, nothing } expect = Expect::header;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty()) continue;
    detail::TraceParser p(source, number);
    p.set_map_size(trace.width, trace.height);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      p.fail(std::string("not valid JSON (") + e.what() + ")");
    }
    if (!j.is_object()) p.fail("a trace line must be a JSON object");
    const auto& type = p.field(j, "type");
    if (!type.is_string()) p.fail("'type' must be a string");
    const std::string kind = type.get<std::string>();
    if (expect == Expect::nothing) p.fail("text after the 'end' line");
    if (expect == Expect::header) {
      if (kind != "header") p.fail("the first line must be the header, found '" + kind + "'");
      const auto& format = p.field(j, "format");
      if (!format.is_string() || format.get<std::string>() != trace_format) {
        p.fail(std::string("unknown trace format (expected ") + trace_format + ")");
      }
      trace.width = p.whole<int>(j, "width", 1, max_trace_side);
      trace.height = p.whole<int>(j, "height", 1, max_trace_side);
      p.set_map_size(trace.width, trace.height);
      const auto& rows = p.field(j, "rows");
      if (!rows.is_array() || rows.size() != static_cast<std::size_t>(trace.height)) {
        p.fail("'rows' must list 'height' rows");
      }
      for (const auto& r : rows) {
        if (!r.is_string() || r.get<std::string>().size() != static_cast<std::size_t>(trace.width)) {
          p.fail("every row must be a string of 'width' cells");
        }
        const std::string row = r.get<std::string>();
        if (row.find_first_not_of(".@") != std::string::npos) p.fail("rows may hold only '.' and '@'");
        trace.rows.push_back(row);
      }
      trace.agents = p.whole<std::size_t>(j, "agents", 1, max_trace_agents);
      trace.seed = p.whole<std::uint64_t>(j, "seed", 0, std::numeric_limits<std::uint64_t>::max());
      trace.max_steps = p.whole<int>(j, "max_steps", 1, max_trace_steps);
      trace.coverable = p.whole<std::size_t>(j, "coverable", 0,
                                             static_cast<std::uint64_t>(trace.width) * static_cast<std::uint64_t>(trace.height));
      trace.narrow = p.cells(j, "narrow");
      if (j.contains("shapes")) {
        try {
          trace.shapes = shape_set_from_json(j["shapes"], "'shapes'");
        } catch (const ShapeFileError& e) {
          p.fail(e.what());
        }
      }
      expect = Expect::reset;
    } else if (expect == Expect::reset) {
      if (kind != "reset") p.fail("the second line must be the reset line, found '" + kind + "'");
      trace.reset = p.frame(j, false, trace.agents, trace.coverable, trace.shapes);
      expect = Expect::step_or_end;
    } else if (kind == "step") {
      trace.steps.push_back(p.frame(j, true, trace.agents, trace.coverable, trace.shapes));
      if (trace.steps.back().t != static_cast<int>(trace.steps.size())) {
        p.fail("step " + std::to_string(trace.steps.back().t) + " out of order (expected " +
               std::to_string(trace.steps.size()) + ")");
      }
    } else if (kind == "end") {
      trace.end_steps = p.whole<int>(j, "steps", 0, max_trace_steps);
      trace.end_coverage = p.percentage(j, "coverage");
      trace.terminated = p.flag(j, "terminated");
      trace.truncated = p.flag(j, "truncated");
      trace.total_return = p.number(j, "return");
      // The end line sums up the lines before it.
      if (static_cast<std::size_t>(trace.end_steps) != trace.steps.size()) {
        p.fail("the end line says " + std::to_string(trace.end_steps) + " steps, the trace has " +
               std::to_string(trace.steps.size()));
      }
      const TraceFrame& last = trace.steps.empty() ? trace.reset : trace.steps.back();
      if (trace.end_coverage != last.coverage) {
        p.fail("the end line's coverage " + std::to_string(trace.end_coverage) + " is not the last line's " +
               std::to_string(last.coverage));
      }
      expect = Expect::nothing;
    } else {
      p.fail("unexpected line type '" + kind + "'");
    }
  }
  if (expect != Expect::nothing) {
    throw TraceError(source + ":" + std::to_string(number + 1) + ": the trace ends before its 'end' line");
  }
  return trace;
}

/// @brief Reads a trace file.
/// @param path The file.
/// @return The trace.
/// @throws TraceError if it cannot be read or is malformed.
inline Trace load_trace(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw TraceError(path.string() + ": cannot open the trace file");
  return parse_trace(in, path.string());
}

/// @brief The file of episode @p episode when an evaluation of @p episodes episodes writes
/// traces to @p path: @p path itself for a single episode, otherwise the episode number
/// before the extension (`run.jsonl` gives `run-0.jsonl`, `run-1.jsonl`, ...).
/// @param path The requested file.
/// @param episode The episode's index.
/// @param episodes The number of episodes.
/// @return The file of that episode.
[[nodiscard]] inline std::filesystem::path trace_path(const std::filesystem::path& path, std::size_t episode,
                                                      std::size_t episodes) {
  if (episodes <= 1) return path;
  std::filesystem::path out = path;
  out.replace_filename(path.stem().string() + "-" + std::to_string(episode) + path.extension().string());
  return out;
}

}  // namespace decpomdp::smorphi
