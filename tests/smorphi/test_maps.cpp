// Map files: the MovingAI loader and its errors, the shipped maps (each needs
// reconfiguration for full coverage), the generator and the checker.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/smorphi/generator.hpp>
#include <decpomdp/smorphi/grid.hpp>
#include <decpomdp/smorphi/map_data.hpp>
#include <decpomdp/smorphi/shapes.hpp>

namespace sm = decpomdp::smorphi;

namespace {

const std::filesystem::path maps_dir = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps";

// The message of the MapError that parsing @p text throws (empty if none).
std::string error_of(const std::string& text) {
  try {
    (void)sm::parse_map(text, "bad.map");
  } catch (const sm::MapError& e) {
    return e.what();
  }
  return "";
}

struct Entry {
  std::string path;
  int size = 0;
  std::uint64_t seed = 0;
  std::string kind;
};

std::vector<Entry> manifest() {
  std::ifstream in(maps_dir / "manifest.txt");
  REQUIRE(in);
  std::vector<Entry> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    Entry e;
    fields >> e.path >> e.size >> e.seed >> e.kind;
    REQUIRE(fields);
    out.push_back(e);
  }
  return out;
}

}  // namespace

TEST_CASE("A MovingAI map loads with x the column and y the row from the top", "[smorphi][maps]") {
  const sm::Grid g = sm::parse_map("type octile\nheight 2\nwidth 3\nmap\n.@G\nSTW\n", "m.map");
  CHECK(g.width() == 3);
  CHECK(g.height() == 2);
  CHECK(g.free({0, 0}));
  CHECK_FALSE(g.free({1, 0}));
  CHECK(g.free({2, 0}));   // G
  CHECK(g.free({0, 1}));   // S
  CHECK_FALSE(g.free({1, 1}));  // T
  CHECK_FALSE(g.free({2, 1}));  // W
  CHECK_FALSE(g.free({3, 0}));  // off the map counts as blocked
  CHECK_FALSE(g.free({0, -1}));
  CHECK(sm::parse_map("type octile\r\nheight 1\r\nwidth 2\r\nmap\r\n.O\r\n").rows() == std::vector<std::string>{".@"});
  // A plain grid without the header.
  const sm::Grid plain = sm::parse_map("..#\n.@.\n\n");
  CHECK(plain.rows() == std::vector<std::string>{"..@", ".@."});
  // The text the writer produces reads back to the same grid.
  CHECK(sm::parse_map(sm::format_map(g)) == g);
}

TEST_CASE("Malformed maps give an error naming file, line and column", "[smorphi][maps]") {
  const std::string head = "type octile\nheight 2\nwidth 3\nmap\n";
  CHECK(error_of("") == "bad.map: empty map file");
  CHECK(error_of("\n\n") == "bad.map: empty map file");
  CHECK(error_of("kind octile\n") .rfind("bad.map:1:1: ", 0) == 0);
  CHECK(error_of("type octile\nheigth 2\nwidth 3\nmap\n...\n...\n").rfind("bad.map:2:1: ", 0) == 0);
  CHECK(error_of("type octile\nheight x\nwidth 3\nmap\n...\n...\n").rfind("bad.map:2:8: ", 0) == 0);
  CHECK(error_of("type octile\nheight 0\nwidth 3\nmap\n").rfind("bad.map:2:8: ", 0) == 0);
  CHECK(error_of("type octile\nheight 2\nwidth 3\nmop\n...\n...\n").rfind("bad.map:4:1: expected 'map'", 0) == 0);
  CHECK(error_of("type octile\nheight 2\n").rfind("bad.map:3:1: missing 'width", 0) == 0);
  SECTION("row length") {
    CHECK(error_of(head + "...\n..\n") == "bad.map:6:3: row 1 has 2 cells, expected 3");
    CHECK(error_of(head + "....\n...\n") == "bad.map:5:4: row 0 has 4 cells, expected 3");
  }
  SECTION("row count") {
    CHECK(error_of(head + "...\n") == "bad.map:6:1: map has 1 rows, expected 2");
    CHECK(error_of(head + "...\n...\n...\n") == "bad.map:7:1: map has more than the 2 rows its header declares");
  }
  SECTION("unknown character") {
    const std::string e = error_of(head + "...\n.x.\n");
    CHECK(e.rfind("bad.map:6:2: unknown map character 'x'", 0) == 0);
    CHECK(error_of(head + "...\n..\t\n").rfind("bad.map:6:3: unknown map character '\\t'", 0) == 0);
    CHECK(error_of("..\n.?\n").rfind("bad.map:2:2: unknown map character '?'", 0) == 0);
  }
  SECTION("huge dimensions") {
    CHECK(error_of("type octile\nheight 5000\nwidth 3\nmap\n").rfind("bad.map:2:8: height is too large", 0) == 0);
    CHECK(error_of("type octile\nheight 2\nwidth 99999999999999999999999\nmap\n")
              .rfind("bad.map:3:7: width is too large", 0) == 0);
  }
  SECTION("a missing file") {
    try {
      (void)sm::load_map(maps_dir / "no_such.map");
      FAIL("no error");
    } catch (const sm::MapError& e) {
      CHECK(std::string(e.what()).find("no_such.map: cannot read the map file") != std::string::npos);
    }
  }
}

TEST_CASE("The manifest lists every shipped map: 13, 16, 18 and 20 for training, validation and test, three comparison maps",
          "[smorphi][maps]") {
  const auto entries = manifest();
  std::set<std::string> listed;
  for (const Entry& e : entries) listed.insert(e.path);
  std::set<std::string> files;
  for (const auto& dir : {"train", "test", "validation", "compare"}) {
    for (const auto& f : std::filesystem::directory_iterator(maps_dir / dir)) {
      files.insert(std::string(dir) + "/" + f.path().filename().string());
    }
  }
  CHECK(files == listed);
  for (const int size : {13, 16, 18, 20}) {
    int train = 0;
    int test = 0;
    int validation = 0;
    for (const Entry& e : entries) {
      train += (e.size == size && e.path.rfind("train/", 0) == 0) ? 1 : 0;
      test += (e.size == size && e.path.rfind("test/", 0) == 0) ? 1 : 0;
      validation += (e.size == size && e.path.rfind("validation/", 0) == 0) ? 1 : 0;
    }
    CHECK(train >= 1);
    CHECK(test >= 3);
    CHECK(validation >= 8);
  }
  int compare = 0;
  for (const Entry& e : entries) compare += e.path.rfind("compare/", 0) == 0 ? 1 : 0;
  CHECK(compare >= 3);
}

TEST_CASE("The validation maps are the generator's maps of their seeds", "[smorphi][maps]") {
  int checked = 0;
  for (const Entry& e : manifest()) {
    if (e.path.rfind("validation/", 0) != 0) continue;
    INFO(e.path);
    sm::GeneratorOptions o;
    o.size = e.size;
    o.seed = e.seed;
    CHECK(sm::generate_map(o) == sm::load_map(maps_dir / e.path));
    ++checked;
  }
  CHECK(checked >= 32);
}

TEST_CASE("Every shipped map needs reconfiguration: O-only and I-only below 100 %, reconfigurable 100 %",
          "[smorphi][maps]") {
  for (const Entry& e : manifest()) {
    INFO(e.path);
    const sm::Grid grid = sm::load_map(maps_dir / e.path);
    CHECK(grid.width() == e.size);
    CHECK(grid.height() == e.size);
    const sm::MapReport r = sm::MapData(grid, sm::ShapeSet::smorphi()).report();
    REQUIRE(r.fixed_coverage.size() == 2);
    CHECK(r.fixed_coverage[0] < 100.0);
    CHECK(r.fixed_coverage[1] < 100.0);
    CHECK(r.reconfigurable_coverage == 100.0);
    CHECK(r.uncoverable == 0);
    CHECK(r.narrow > 0);
    CHECK(r.obstacle_density >= 10.0);
    CHECK(r.obstacle_density <= 20.0);
    if (e.kind == "comparison") CHECK(r.fixed_team_coverage < 100.0);
  }
}

TEST_CASE("The checker's fixed-shape coverage is the best component of that shape's placements",
          "[smorphi][maps]") {
  // Two 5 x 5 rooms joined by a 1-high slit at row 2, x 5..8: an O cannot pass, an I can.
  const std::vector<std::string> rows{".....@@@@.....", ".....@@@@.....", "..............", ".....@@@@.....",
                                      ".....@@@@....."};
  const sm::MapData map(sm::Grid::from_rows(rows), sm::ShapeSet::smorphi());
  const sm::MapReport r = map.report();
  CHECK(r.free == 54);
  CHECK(r.coverable == 54);
  CHECK(r.narrow == 4);  // the slit
  for (int x = 5; x <= 8; ++x) CHECK(map.narrow(map.grid().index({x, 2})));
  CHECK(r.fixed_coverage[0] == Approx(100.0 * 25 / 54));  // one room
  CHECK(r.fixed_coverage[1] == Approx(100.0));            // an I passes the slit and sweeps both rooms by rows
  CHECK(r.fixed_team_coverage == Approx(100.0));
  CHECK(r.reconfigurable_coverage == Approx(100.0));
}

TEST_CASE("The generator makes maps that meet the requirements, the same for the same seed", "[smorphi][maps]") {
  for (const int size : {13, 16, 18, 20}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      sm::GeneratorOptions o;
      o.size = size;
      o.seed = seed;
      const sm::Grid g = sm::generate_map(o);
      INFO("size " << size << " seed " << seed);
      CHECK(g.width() == size);
      CHECK(sm::meets_requirements(sm::MapData(g, sm::ShapeSet::smorphi()).report(), o));
      CHECK(sm::generate_map(o) == g);
      o.seed = seed + 100;
      CHECK_FALSE(sm::generate_map(o) == g);
    }
  }
  sm::GeneratorOptions c;
  c.size = 13;
  c.seed = 9;
  c.kind = sm::MapKind::comparison;
  CHECK(sm::MapData(sm::generate_map(c), sm::ShapeSet::smorphi()).report().fixed_team_coverage < 100.0);
  sm::GeneratorOptions bad;
  bad.size = 5;
  CHECK_THROWS_AS(sm::generate_map(bad), std::invalid_argument);
}
