// Shape sets as data: the checks a shape and a transition must pass (a chain of hinged,
// edge-connected modules turning about a joint without passing through the others), shape
// files with their errors, and the shipped sets: the paper's O/I and the seven tetrominoes.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/smorphi/shape_file.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "scenario.hpp"

namespace sm = decpomdp::smorphi;
using scenario::Options;
using scenario::Scenario;
using scenario::open_map;
using scenario::reconfigure;
using sm::Cell;
using sm::Pose;

namespace {

const std::filesystem::path shapes_dir = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/shapes";

// The error a shape file text gets, or empty if it reads.
std::string file_error(const std::string& text) {
  try {
    (void)sm::parse_shape_set(text, "s.json");
  } catch (const sm::ShapeFileError& e) {
    return e.what();
  }
  return {};
}

// A one-shape file whose shape has these modules, with these transitions.
std::string file_with(const std::string& shapes, const std::string& transitions = "[]") {
  return R"({"format": "smorphi-shapes/1", "shapes": )" + shapes + R"(, "transitions": )" + transitions + "}";
}

// A footprint moved so that its top-left cell is at (0, 0), as a set.
std::set<std::pair<int, int>> normalised(const std::vector<Cell>& cells) {
  int x0 = cells.front().x;
  int y0 = cells.front().y;
  for (const Cell c : cells) {
    x0 = std::min(x0, c.x);
    y0 = std::min(y0, c.y);
  }
  std::set<std::pair<int, int>> out;
  for (const Cell c : cells) out.insert({c.x - x0, c.y - y0});
  return out;
}

}  // namespace

TEST_CASE("A shape is a chain of hinged modules in one edge-connected piece", "[smorphi][shapes]") {
  sm::ShapeSet s = sm::ShapeSet::smorphi();
  // The issue's "T" whose fourth module touches none of the others.
  CHECK_THROWS_WITH(s.add_shape({"T", {{0, 0}, {1, 0}, {2, 0}, {1, 2}}}), Catch::Contains("share no corner"));
  CHECK_THROWS_WITH(s.add_shape({"T", {{0, 0}, {1, 0}, {2, 0}, {3, 1}}}), Catch::Contains("not edge-connected"));
  CHECK_THROWS_WITH(s.add_shape({"N", {{0, 0}, {2, 0}, {1, 0}, {3, 0}}}),
                    Catch::Contains("M1 and M2 are hinged together but share no corner"));
  // A T is a chain whose last joint is at a corner: M3 (2, 0) and M4 (1, 1) share (2, 1).
  CHECK_NOTHROW(s.add_shape({"T", {{0, 0}, {1, 0}, {2, 0}, {1, 1}}}));
}

TEST_CASE("A transition turns the modules on one side of a joint about a corner of it", "[smorphi][shapes]") {
  sm::ShapeSet s = sm::ShapeSet::smorphi();
  s.add_shape({"J", {{0, 0}, {1, 0}, {2, 0}, {2, 1}}});
  s.add_shape({"L", {{0, 0}, {0, -1}, {1, -1}, {2, -1}}});
  // M4 of the I turning down about the corner under the M3-M4 joint lands as the J.
  CHECK_NOTHROW(s.add_transition("I", "J", {3}, {3, 1}, 2));
  CHECK_THROWS_WITH(s.add_transition("I", "J", {3}, {4, 1}, 2), Catch::Contains("not a corner shared by modules M3 and M4"));
  CHECK_THROWS_WITH(s.add_transition("I", "J", {1, 3}, {3, 1}, 2), Catch::Contains("first or the last ones"));
  CHECK_THROWS_WITH(s.add_transition("I", "J", {0, 1, 2, 3}, {3, 1}, 2), Catch::Contains("first or the last ones"));
  // M1 turned clockwise about (1, 1) would sweep through M2; counter-clockwise it lands as the L.
  CHECK_THROWS_WITH(s.add_transition("I", "L", {0}, {1, 1}, 2), Catch::Contains("pass through module M2"));
  const std::size_t to_l = s.add_transition("I", "L", {0}, {1, 1}, -2);
  CHECK(s.transitions()[to_l].anchor_shift == Cell{1, 1});
  for (const Cell c : s.transitions()[to_l].workspace) CHECK(c != Cell{1, 0});
}

TEST_CASE("The shipped O/I file is the paper's set, and a set written out reads back the same", "[smorphi][shapes]") {
  const sm::ShapeSet paper = sm::load_shape_set(shapes_dir / "smorphi.json");
  CHECK(paper == sm::ShapeSet::smorphi());
  const sm::ShapeSet tetrominoes = sm::load_shape_set(shapes_dir / "tetrominoes.json");
  CHECK(sm::shape_set_from_json(sm::shape_set_json(tetrominoes), "written") == tetrominoes);
  CHECK_FALSE(tetrominoes == paper);
  // A workspace left out is the swept cells; written out, every workspace is listed.
  const auto written = sm::shape_set_json(tetrominoes);
  for (const auto& t : written["transitions"]) CHECK_FALSE(t["workspace"].empty());
}

TEST_CASE("The tetromino set: the seven one-sided tetrominoes, reachable from one another", "[smorphi][shapes]") {
  const sm::ShapeSet s = sm::load_shape_set(shapes_dir / "tetrominoes.json");
  REQUIRE(s.size() == 7);
  // Each name's footprint is that tetromino in one of its rotations.
  const std::vector<std::pair<std::string, std::vector<Cell>>> canonical{
      {"I", {{0, 0}, {1, 0}, {2, 0}, {3, 0}}}, {"O", {{0, 0}, {1, 0}, {0, 1}, {1, 1}}},
      {"T", {{0, 0}, {1, 0}, {2, 0}, {1, 1}}}, {"J", {{0, 0}, {1, 0}, {2, 0}, {2, 1}}},
      {"L", {{0, 0}, {1, 0}, {2, 0}, {0, 1}}}, {"S", {{1, 0}, {2, 0}, {0, 1}, {1, 1}}},
      {"Z", {{0, 0}, {1, 0}, {1, 1}, {2, 1}}}};
  for (const auto& [name, cells] : canonical) {
    INFO(name);
    const auto index = s.find(name);
    REQUIRE(index);
    std::vector<Cell> turned = cells;
    bool found = false;
    for (int k = 0; k < 4; ++k) {
      found = found || normalised(turned) == normalised(s.shape(*index).footprint);
      for (Cell& c : turned) c = {-c.y, c.x};
    }
    CHECK(found);
  }
  // O and I are the paper's, with its transitions first.
  CHECK(s.shape(0).footprint == sm::ShapeSet::smorphi().shape(0).footprint);
  CHECK(s.shape(1).footprint == sm::ShapeSet::smorphi().shape(1).footprint);
  CHECK(s.transitions()[0].workspace == sm::ShapeSet::smorphi().transitions()[0].workspace);
  // Every transition can be undone over the same cells of the map (the reverse's workspace
  // is relative to the anchor after the turn), and every shape reaches every other.
  const auto cells_at = [](const std::vector<Cell>& cells, Cell offset) {
    std::set<std::pair<int, int>> out;
    for (const Cell c : cells) out.insert({c.x + offset.x, c.y + offset.y});
    return out;
  };
  for (const sm::Transition& t : s.transitions()) {
    const bool undone = std::any_of(s.transitions().begin(), s.transitions().end(), [&](const sm::Transition& back) {
      return back.from == t.to && back.to == t.from && back.quarter_turns == -t.quarter_turns &&
             back.moving == t.moving && cells_at(back.workspace, t.anchor_shift) == cells_at(t.workspace, {0, 0});
    });
    INFO(s.shape(t.from).name << " -> " << s.shape(t.to).name);
    CHECK(undone);
  }
  for (std::size_t from = 0; from < s.size(); ++from) {
    std::vector<bool> reached(s.size(), false);
    std::vector<std::size_t> frontier{from};
    reached[from] = true;
    while (!frontier.empty()) {
      const std::size_t at = frontier.back();
      frontier.pop_back();
      for (const std::size_t t : s.transitions_from(at)) {
        if (!reached[s.transitions()[t].to]) {
          reached[s.transitions()[t].to] = true;
          frontier.push_back(s.transitions()[t].to);
        }
      }
    }
    CHECK(std::count(reached.begin(), reached.end(), true) == 7);
  }
  CHECK(s.max_transitions_from() == 3);
}

TEST_CASE("A tetromino robot reconfigures through its transitions and a wall blocks a workspace",
          "[smorphi][shapes][rules]") {
  Options options;
  options.shapes = sm::load_shape_set(shapes_dir / "tetrominoes.json");
  const std::size_t shape_i = *options.shapes.find("I");
  const std::size_t shape_j = *options.shapes.find("J");
  const std::size_t shape_t = *options.shapes.find("T");
  const std::size_t shape_s = *options.shapes.find("S");
  Scenario w(open_map(10, 10), {{{2, 4}, shape_i}}, {}, options);
  CHECK(w.world().action_count(0) == 7);
  w.step({reconfigure + 1});  // I's second transition: M4 down, the J
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 4}, shape_j});
  CHECK(w.cells(0) == std::vector<Cell>{{2, 4}, {3, 4}, {4, 4}, {4, 5}});
  w.step({reconfigure + 1});  // J's second: M4 a quarter turn under M3, the T
  REQUIRE(w.legal(0));
  CHECK(w.pose(0) == Pose{{2, 4}, shape_t});
  CHECK(w.cells(0) == std::vector<Cell>{{2, 4}, {3, 4}, {4, 4}, {3, 5}});
  w.step({reconfigure + 1});  // T's second: M1 a quarter turn down about the lower corner of the M1-M2 joint, the S
  REQUIRE(w.legal(0));
  CHECK(w.pose(0).shape == shape_s);
  CHECK(w.cells(0) == std::vector<Cell>{{2, 5}, {3, 4}, {4, 4}, {3, 5}});

  SECTION("a wall where the turning module passes blocks the transition") {
    auto rows = open_map(10, 10);
    rows[5][5] = '@';  // (5, 5): M4 of the I at (5, 4) passes it on its half turn about (5, 5) to (4, 5)
    Scenario b(rows, {{{2, 4}, shape_i}}, {}, options);
    b.step({reconfigure + 1});
    CHECK_FALSE(b.legal(0));
    CHECK(b.pose(0) == Pose{{2, 4}, shape_i});
  }
}

TEST_CASE("A bad shape file is refused with the file and the line and column or the field", "[smorphi][shapes]") {
  CHECK(file_error("{\n  \"format\": \"smorphi-shapes/1\",\n  \"shapes\": [,]\n}").rfind("s.json:3:14: not valid JSON", 0) == 0);
  CHECK(file_error("{\"format\": 1E400}").rfind("s.json:1:12: not valid JSON ([json.exception.out_of_range.406] number "
                                                "overflow parsing '1E400')",
                                                0) == 0);
  CHECK(file_error("{\"format\": \"other\", \"shapes\": []}").rfind("s.json: format: expected \"smorphi-shapes/1\"", 0) == 0);
  CHECK(file_error(R"({"format": "smorphi-shapes/1"})") == "s.json: the field 'shapes' is missing");
  CHECK(file_error(file_with(R"([{"name": "O"}])")) == "s.json: shapes[0]: the field 'modules' is missing");
  CHECK(file_error(file_with(R"([{"name": "O", "modules": [[0, 0], [1]]}])")) ==
        "s.json: shapes[0].modules[1]: expected a cell [x, y], found [1]");
  CHECK(file_error(file_with(R"([{"name": "O", "modules": [[0, 0], [1, 0.5]]}])")) ==
        "s.json: shapes[0].modules[1][1]: expected an integer, found 0.5");
  CHECK(file_error(file_with(R"([{"name": "O", "modules": [[0, 0]], "colour": "red"}])")) ==
        "s.json: shapes[0]: unknown field 'colour'");
  CHECK(file_error(file_with(R"([{"name": "T", "modules": [[0, 0], [1, 0], [2, 0], [1, 2]]}])")) ==
        "s.json: shapes[0]: ShapeSet::add_shape(\"T\"): modules M3 and M4 are hinged together but share no corner");
  const std::string two = R"([{"name": "O", "modules": [[0, 0], [1, 0], [1, 1], [0, 1]]},
                              {"name": "I", "modules": [[0, 0], [1, 0], [2, 0], [3, 0]]}])";
  CHECK(file_error(file_with(two, R"([{"from": "O", "to": "I", "moving": [3, 5], "hinge": [2, 1], "quarter_turns": -2}])")) ==
        "s.json: transitions[0].moving[1]: module 5 does not exist (the shapes have modules 1..4)");
  CHECK(file_error(file_with(two, R"([{"from": "O", "to": "I", "moving": [3, 4], "hing": [2, 1], "quarter_turns": -2}])")) ==
        "s.json: transitions[0]: unknown field 'hing'");
  CHECK(file_error(file_with(two, R"([{"from": "O", "to": "Q", "moving": [3, 4], "hinge": [2, 1], "quarter_turns": -2}])"))
            .find("transitions[0]: ShapeSet::add_transition(O -> Q): unknown shape 'Q'") != std::string::npos);
  CHECK(file_error(file_with(two, R"([{"from": "O", "to": "I", "moving": [3, 4], "hinge": [2, 1], "quarter_turns": -2}])"))
            .empty());
  CHECK_THROWS_WITH(sm::load_shape_set(shapes_dir / "no_such.json"), Catch::Contains("no_such.json: cannot open"));
}
