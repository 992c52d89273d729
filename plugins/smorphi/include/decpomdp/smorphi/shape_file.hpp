/// @file shape_file.hpp
/// @brief Shape sets as JSON files (format `smorphi-shapes/1`), read with errors that name
/// the file and the line and column (syntax) or the field (content), and written back.
///
/// @code{.json}
/// {"format": "smorphi-shapes/1",
///  "shapes": [{"name": "O", "modules": [[0, 0], [1, 0], [1, 1], [0, 1]]},
///             {"name": "I", "modules": [[0, 0], [1, 0], [2, 0], [3, 0]]}],
///  "transitions": [{"from": "O", "to": "I", "moving": [3, 4], "hinge": [2, 1], "quarter_turns": -2},
///                  {"from": "I", "to": "O", "moving": [3, 4], "hinge": [2, 1], "quarter_turns": 2}]}
/// @endcode
///
/// A shape lists its modules' cells `[x, y]` relative to module M1 (so the first is
/// `[0, 0]`) in hinge order: M1 is hinged to M2, M2 to M3, and so on. A transition turns
/// the modules `moving` (numbers 1..n: the first or the last ones of the chain) by
/// `quarter_turns` x 90 degrees (+: clockwise on screen, x right and y down) about the grid
/// point `hinge`, relative to M1. Its `workspace`, the cells that must be free, is optional:
/// without it the cells the moving modules sweep (swept_cells). ShapeSet checks the rest
/// (edge-connected shapes, hinges at shared corners, landing on the target shape).
#pragma once

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/smorphi/grid.hpp"
#include "decpomdp/smorphi/shapes.hpp"

namespace decpomdp::smorphi {

/// @brief The shape file format's name.
inline constexpr const char* shapes_format = "smorphi-shapes/1";

/// @brief A shape file that cannot be read; the message names the file and where.
class ShapeFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

class ShapeReader {
 public:
  explicit ShapeReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw ShapeFileError(source_ + ": " + (field.empty() ? "" : field + ": ") + what);
  }

  const nlohmann::json& member(const nlohmann::json& object, const std::string& field, const std::string& key) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(field, "the field '" + key + "' is missing");
    return *it;
  }

  void only_keys(const nlohmann::json& object, const std::string& field, std::initializer_list<std::string_view> keys) const {
    if (!object.is_object()) fail(field, "expected an object");
    for (const auto& [key, value] : object.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) fail(field, "unknown field '" + key + "'");
    }
  }

  int integer(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_number_integer()) fail(field, "expected an integer, found " + v.dump());
    const auto value = v.get<long long>();
    if (value < -1000 || value > 1000) fail(field, "expected an integer in -1000..1000, found " + v.dump());
    return static_cast<int>(value);
  }

  std::string text(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_string()) fail(field, "expected a string, found " + v.dump());
    return v.get<std::string>();
  }

  Cell cell(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_array() || v.size() != 2) fail(field, "expected a cell [x, y], found " + v.dump());
    return {integer(v[0], field + "[0]"), integer(v[1], field + "[1]")};
  }

  std::vector<Cell> cells(const nlohmann::json& v, const std::string& field) const {
    if (!v.is_array()) fail(field, "expected a list of cells [x, y]");
    std::vector<Cell> out;
    for (std::size_t i = 0; i < v.size(); ++i) out.push_back(cell(v[i], field + "[" + std::to_string(i) + "]"));
    return out;
  }

  ShapeSet read(const nlohmann::json& file) const {
    only_keys(file, "", {"format", "name", "shapes", "transitions"});
    const nlohmann::json& format = member(file, "", "format");
    if (format != shapes_format) fail("format", std::string("expected \"") + shapes_format + "\", found " + format.dump());
    ShapeSet set;
    const nlohmann::json& shapes = member(file, "", "shapes");
    if (!shapes.is_array() || shapes.empty()) fail("shapes", "expected a non-empty list of shapes");
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      const std::string field = "shapes[" + std::to_string(i) + "]";
      only_keys(shapes[i], field, {"name", "modules"});
      Shape shape{text(member(shapes[i], field, "name"), field + ".name"),
                  cells(member(shapes[i], field, "modules"), field + ".modules")};
      try {
        set.add_shape(std::move(shape));
      } catch (const std::invalid_argument& e) {
        fail(field, e.what());
      }
    }
    const auto transitions = file.find("transitions");
    if (transitions == file.end()) return set;
    if (!transitions->is_array()) fail("transitions", "expected a list of transitions");
    for (std::size_t i = 0; i < transitions->size(); ++i) {
      const nlohmann::json& t = (*transitions)[i];
      const std::string field = "transitions[" + std::to_string(i) + "]";
      only_keys(t, field, {"from", "to", "moving", "hinge", "quarter_turns", "workspace"});
      const nlohmann::json& moving = member(t, field, "moving");
      if (!moving.is_array()) fail(field + ".moving", "expected a list of module numbers (1 for M1)");
      std::vector<std::size_t> modules;
      for (std::size_t k = 0; k < moving.size(); ++k) {
        const int m = integer(moving[k], field + ".moving[" + std::to_string(k) + "]");
        if (m < 1 || static_cast<std::size_t>(m) > set.module_count()) {
          fail(field + ".moving[" + std::to_string(k) + "]",
               "module " + std::to_string(m) + " does not exist (the shapes have modules 1.." +
                   std::to_string(set.module_count()) + ")");
        }
        modules.push_back(static_cast<std::size_t>(m - 1));
      }
      std::optional<std::vector<Cell>> workspace;
      if (t.contains("workspace")) workspace = cells(t["workspace"], field + ".workspace");
      try {
        set.add_transition(text(member(t, field, "from"), field + ".from"), text(member(t, field, "to"), field + ".to"),
                           std::move(modules), cell(member(t, field, "hinge"), field + ".hinge"),
                           integer(member(t, field, "quarter_turns"), field + ".quarter_turns"), std::move(workspace));
      } catch (const std::invalid_argument& e) {
        fail(field, e.what());
      }
    }
    return set;
  }

 private:
  std::string source_;
};

// Cells as lists [[x, y], ...] (shape files and traces).
inline nlohmann::ordered_json cells_json(const std::vector<Cell>& cells) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const Cell& c : cells) out.push_back(nlohmann::ordered_json::array({c.x, c.y}));
  return out;
}

}  // namespace detail

/// @brief Reads a shape set from a JSON value (a file's contents, or the set a policy or a
/// trace records).
/// @param file The JSON value.
/// @param source What to name in errors (a file path, "policy.ckpt: environment.shape_set").
/// @return The set.
/// @throws ShapeFileError naming @p source and the field.
inline ShapeSet shape_set_from_json(const nlohmann::json& file, const std::string& source) {
  return detail::ShapeReader(source).read(file);
}

/// @brief Reads a shape set from JSON text.
/// @param text The text.
/// @param source What to name in errors.
/// @return The set.
/// @throws ShapeFileError naming @p source with the line and column of a syntax error, or
/// the field of a bad value.
inline ShapeSet parse_shape_set(std::string_view text, const std::string& source) {
  const auto at = [&](std::size_t offset) {
    std::size_t line = 1;
    std::size_t column = 1;
    for (std::size_t i = 0; i < std::min(offset, text.size()); ++i) {
      column = text[i] == '\n' ? 1 : column + 1;
      line += text[i] == '\n' ? 1 : 0;
    }
    return source + ":" + std::to_string(line) + ":" + std::to_string(column);
  };
  nlohmann::json file;
  try {
    file = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts from 1 and points at (or just past) the offending character; the
    // parser's own text repeats the position: "[json...] parse error at line 1, column 3: what".
    const std::string what = e.what();
    const auto position = what.find("column ");
    const auto detail = position == std::string::npos ? position : what.find(": ", position);
    throw ShapeFileError(at(e.byte == 0 ? 0 : e.byte - 1) + ": not valid JSON (" +
                         (detail == std::string::npos ? what : what.substr(detail + 2)) + ")");
  } catch (const nlohmann::json::exception& e) {
    // A number too large for any type ("number overflow parsing '1E400'"): placed by its text.
    const std::string what = e.what();
    const auto quote = what.find("parsing '");
    const std::string literal = quote == std::string::npos ? "" : what.substr(quote + 9, what.size() - quote - 10);
    const auto offset = literal.empty() ? std::string_view::npos : text.find(literal);
    throw ShapeFileError((offset == std::string_view::npos ? source : at(offset)) + ": not valid JSON (" + what + ")");
  }
  return shape_set_from_json(file, source);
}

/// @brief Reads a shape file.
/// @param path The file.
/// @return The set.
/// @throws ShapeFileError naming the file (unreadable, bad JSON with line and column, a bad field).
inline ShapeSet load_shape_set(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ShapeFileError(path.string() + ": cannot open the shape file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_shape_set(text.str(), path.string());
}

/// @brief A shape set as the file format writes it, every workspace listed, so that reading
/// it back gives the same set whatever swept_cells() computes.
/// @param set The set.
/// @return The JSON value.
inline nlohmann::ordered_json shape_set_json(const ShapeSet& set) {
  nlohmann::ordered_json out;
  out["format"] = shapes_format;
  out["shapes"] = nlohmann::ordered_json::array();
  for (const Shape& s : set.shapes()) {
    out["shapes"].push_back({{"name", s.name}, {"modules", detail::cells_json(s.footprint)}});
  }
  out["transitions"] = nlohmann::ordered_json::array();
  for (const Transition& t : set.transitions()) {
    nlohmann::ordered_json moving = nlohmann::ordered_json::array();
    for (const std::size_t m : t.moving) moving.push_back(m + 1);
    out["transitions"].push_back({{"from", set.shape(t.from).name},
                                  {"to", set.shape(t.to).name},
                                  {"moving", std::move(moving)},
                                  {"hinge", nlohmann::ordered_json::array({t.hinge.x, t.hinge.y})},
                                  {"quarter_turns", t.quarter_turns},
                                  {"workspace", detail::cells_json(t.workspace)}});
  }
  return out;
}

}  // namespace decpomdp::smorphi
