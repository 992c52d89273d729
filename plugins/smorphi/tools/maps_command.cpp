// smorphi maps check FILE [--json]
// smorphi maps generate --size N --seed S --out FILE [--comparison] [--min-density D] [--max-density D]
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include <decpomdp/smorphi/generator.hpp>
#include <decpomdp/smorphi/grid.hpp>
#include <decpomdp/smorphi/map_data.hpp>
#include <decpomdp/smorphi/shapes.hpp>

#include "commands.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;

struct CheckOptions {
  std::string file;
  bool json = false;
  sm::ShapeSet shapes = sm::ShapeSet::smorphi();
};

struct GenerateOptions {
  int size = 13;
  std::uint64_t seed = 0;
  std::string out;
  bool comparison = false;
  double min_density = 0.10;
  double max_density = 0.20;
  sm::ShapeSet shapes = sm::ShapeSet::smorphi();
};

std::string lower(const std::string& shape) {
  std::string key;
  for (char c : shape) key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return key;
}

// `o_only_coverage`: what one robot fixed in the shape covers (spec section 8).
std::string coverage_key(const std::string& shape) { return lower(shape) + "_only_coverage"; }

// `i_only_cells`: the coverable cells that only this shape's placements cover.
std::string cells_key(const std::string& shape) { return lower(shape) + "_only_cells"; }

void run_check(const CheckOptions& o) {
  const sm::Grid grid = sm::load_map(o.file);
  const sm::MapReport r = sm::MapData(grid, o.shapes).report();
  if (o.json) {
    nlohmann::ordered_json j;
    j["width"] = r.width;
    j["height"] = r.height;
    j["free"] = r.free;
    j["coverable"] = r.coverable;
    j["narrow"] = r.narrow;
    for (std::size_t s = 0; s < r.shape_names.size(); ++s) j[coverage_key(r.shape_names[s])] = r.fixed_coverage[s];
    j["reconfigurable_coverage"] = r.reconfigurable_coverage;
    j["uncoverable"] = r.uncoverable;
    j["obstacle_density"] = r.obstacle_density;
    j["fixed_team_coverage"] = r.fixed_team_coverage;
    for (std::size_t s = 0; s < r.shape_names.size(); ++s) j[cells_key(r.shape_names[s])] = r.only_by_shape[s];
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("map %s\n", o.file.c_str());
  std::printf("width %d\nheight %d\nfree %zu\ncoverable %zu\nnarrow %zu\n", r.width, r.height, r.free, r.coverable,
              r.narrow);
  for (std::size_t s = 0; s < r.shape_names.size(); ++s) {
    std::printf("%s %.2f\n", coverage_key(r.shape_names[s]).c_str(), r.fixed_coverage[s]);
  }
  std::printf("reconfigurable_coverage %.2f\n", r.reconfigurable_coverage);
  std::printf("uncoverable %zu\nobstacle_density %.2f\nfixed_team_coverage %.2f\n", r.uncoverable, r.obstacle_density,
              r.fixed_team_coverage);
  for (std::size_t s = 0; s < r.shape_names.size(); ++s) {
    std::printf("%s %zu\n", cells_key(r.shape_names[s]).c_str(), r.only_by_shape[s]);
  }
}

void run_generate(const GenerateOptions& o) {
  sm::GeneratorOptions g;
  g.size = o.size;
  g.seed = o.seed;
  g.kind = o.comparison ? sm::MapKind::comparison : sm::MapKind::training;
  g.min_density = o.min_density;
  g.max_density = o.max_density;
  const sm::Grid grid = sm::generate_map(g);
  sm::save_map(grid, o.out);
  const sm::MapReport r = sm::MapData(grid, o.shapes).report();
  std::printf("wrote %s: %dx%d, %zu free, %zu narrow, density %.1f %%", o.out.c_str(), r.width, r.height, r.free,
              r.narrow, r.obstacle_density);
  for (std::size_t s = 0; s < r.shape_names.size(); ++s) {
    std::printf(", %s-only %.1f %%", r.shape_names[s].c_str(), r.fixed_coverage[s]);
  }
  std::printf("\n");
}

}  // namespace

void add_maps_command(CLI::App& app) {
  CLI::App* maps = app.add_subcommand("maps", "Check and generate map files (MovingAI format)");
  maps->require_subcommand(1);

  auto check = std::make_shared<CheckOptions>();
  CLI::App* c = maps->add_subcommand(
      "check", "Print a map's size, free, coverable and narrow cells, the coverage a robot fixed in each shape "
               "and a reconfigurable one can reach, and the cells only one shape reaches");
  c->add_option("file", check->file, "The map file")->required();
  c->add_flag("--json", check->json, "Print one JSON object");
  add_shapes_flag(*c, check->shapes);
  c->callback([check] { run_check(*check); });

  auto gen = std::make_shared<GenerateOptions>();
  CLI::App* g = maps->add_subcommand("generate", "Generate a map that needs reconfiguration from a seed");
  g->add_option("--size", gen->size, "Width and height (11 to 64)")->required()->check(CLI::Range(11, 64));
  g->add_option("--seed", gen->seed, "The map's seed")->required()->check(whole_number(false));
  g->add_option("--out", gen->out, "The map file to write")->required();
  g->add_flag("--comparison", gen->comparison,
              "A comparison map: one fixed O plus one fixed I robot cannot cover it either");
  g->add_option("--min-density", gen->min_density, "Lowest obstacle density (0 to 1)")->capture_default_str();
  g->add_option("--max-density", gen->max_density, "Highest obstacle density (0 to 1)")->capture_default_str();
  add_shapes_flag(*g, gen->shapes);
  g->callback([gen] { run_generate(*gen); });
}

}  // namespace smorphi_cli
