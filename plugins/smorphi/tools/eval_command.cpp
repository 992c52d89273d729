// smorphi eval (--map FILE... | --generated SIZE:FIRST:COUNT) --agents N (--planner random|greedy|plan | --policy FILE)
//              [world flags] --episodes E --seed S [--trace FILE] [--json] [--show] [...]
//
// Several maps: the same episode seeds on each; the summary pools all episodes and each
// map's own summary comes first.
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <decpomdp/smorphi/evaluate.hpp>
#include <decpomdp/smorphi/generator.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/render.hpp>
#include <decpomdp/smorphi/shape_file.hpp>
#include <decpomdp/smorphi/trace.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "commands.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;

struct EvalOptions : WorldFlags {
  std::vector<std::string> maps;
  std::string generated;  // SIZE:FIRST:COUNT
  std::string planner;
  std::string policy;
  bool sample = false;
  std::size_t episodes = 1;
  std::uint64_t seed = 0;
  std::string trace;
  bool json = false;
  bool show = false;
  std::optional<int> show_delay_ms;
};

// Forwards every event to several observers.
class Observers final : public sm::EpisodeObserver {
 public:
  std::vector<sm::EpisodeObserver*> list;
  void on_reset(const sm::WorldState& w, std::uint64_t seed) override {
    for (auto* o : list) o->on_reset(w, seed);
  }
  void on_step(const sm::WorldState& w, std::span<const int> a, const sm::StepEvents& e,
               std::span<const float> r) override {
    for (auto* o : list) o->on_step(w, a, e, r);
  }
  void on_end(const sm::EpisodeResult& r) override {
    for (auto* o : list) o->on_end(r);
  }
};

// The controller named on the command line.
std::unique_ptr<sm::Controller> make_controller(const EvalOptions& o) {
  if (!o.policy.empty()) return std::make_unique<sm::PolicyController>(decpomdp::train::Policy::load(o.policy), !o.sample);
  return make_baseline(o.planner, o, "--planner");
}

std::vector<NamedMap> eval_maps(const EvalOptions& o) {
  if (!o.generated.empty()) return generated_maps(o.generated, "--generated", o.shapes);
  std::vector<NamedMap> out;
  for (const std::string& path : o.maps) {
    auto map = std::make_shared<const sm::MapData>(sm::load_map(path), o.shapes);
    const sm::MapReport report = map->report();
    if (report.uncoverable > 0) {
      std::cerr << "smorphi: warning: " << path << ": " << report.uncoverable << " of " << report.free
                << " free cells are not coverable (coverage counts the " << report.coverable << " coverable ones)\n";
    }
    out.push_back({path, std::move(map)});
  }
  return out;
}

nlohmann::ordered_json summary_json(const sm::EvaluationSummary& summary) {
  nlohmann::ordered_json j;
  nlohmann::ordered_json episodes = nlohmann::ordered_json::array();
  for (const auto& r : summary.episodes) {
    nlohmann::ordered_json e;
    e["steps"] = r.steps;
    e["coverage"] = r.coverage;
    e["return"] = r.total_return;
    e["terminated"] = r.terminated;
    e["reconfigurations"] = r.reconfigurations;
    episodes.push_back(std::move(e));
  }
  j["episodes"] = std::move(episodes);
  j["mean_coverage"] = summary.mean_coverage;
  j["mean_steps"] = summary.mean_steps;
  j["success_rate"] = summary.success_rate;
  j["mean_return"] = summary.mean_return;
  j["mean_reconfigurations"] = summary.mean_reconfigurations;
  return j;
}

void run_eval(const EvalOptions& o) {
  if (o.episodes == 0) throw UsageError("--episodes must be at least 1");
  const std::vector<NamedMap> maps = eval_maps(o);
  if (maps.size() > 1 && (!o.trace.empty() || o.show)) throw UsageError("--trace and --show take one map");
  std::unique_ptr<sm::Controller> controller = make_controller(o);
  if (maps.size() > 1) {
    sm::EvaluationSummary pooled;
    nlohmann::ordered_json per_map = nlohmann::ordered_json::array();
    for (const NamedMap& m : maps) {
      sm::World world = sm::make_world(m.data, world_config(o));
      const sm::EvaluationSummary summary = sm::evaluate(world, *controller, o.episodes, o.seed);
      pooled.episodes.insert(pooled.episodes.end(), summary.episodes.begin(), summary.episodes.end());
      if (o.json) {
        nlohmann::ordered_json j;
        j["map"] = m.name;
        j.update(summary_json(summary));
        per_map.push_back(std::move(j));
      } else {
        std::printf("map %s: coverage %.2f %%, steps %.2f, success %.6f, return %.2f\n", m.name.c_str(),
                    summary.mean_coverage, summary.mean_steps, summary.success_rate, summary.mean_return);
      }
    }
    pooled = sm::summarise(std::move(pooled.episodes));
    if (o.json) {
      nlohmann::ordered_json j;
      j["agents"] = o.agents;
      j["planner"] = controller->name();
      j["seed"] = o.seed;
      j["maps"] = std::move(per_map);
      nlohmann::ordered_json all = summary_json(pooled);
      all.erase("episodes");
      j.update(all);
      std::cout << j.dump() << "\n";
      return;
    }
    std::printf("maps %zu\nepisodes %zu\nmean_coverage %.2f\nmean_steps %.2f\nsuccess_rate %.6f\nmean_return %.2f\n"
                "mean_reconfigurations %.2f\n",
                maps.size(), pooled.episodes.size(), pooled.mean_coverage, pooled.mean_steps, pooled.success_rate,
                pooled.mean_return, pooled.mean_reconfigurations);
    return;
  }
  const auto& map = maps.front().data;
  sm::World world = sm::make_world(map, world_config(o));

  const bool tty = isatty(fileno(stdout)) != 0;
  sm::TerminalView view(std::cout, std::chrono::milliseconds(o.show_delay_ms.value_or(tty ? 80 : 0)), tty);
  std::ofstream trace_file;
  std::unique_ptr<sm::TraceWriter> trace;
  Observers observers;
  const auto observer_for = [&](std::size_t e) -> sm::EpisodeObserver* {
    observers.list.clear();
    if (o.show) observers.list.push_back(&view);
    if (!o.trace.empty()) {
      const auto path = sm::trace_path(o.trace, e, o.episodes);
      trace.reset();
      trace_file.close();
      trace_file.open(path);
      if (!trace_file) throw UsageError("--trace: cannot write " + path.string());
      trace = std::make_unique<sm::TraceWriter>(trace_file);
      observers.list.push_back(trace.get());
    }
    return observers.list.empty() ? nullptr : &observers;
  };
  const sm::EvaluationSummary summary = sm::evaluate(world, *controller, o.episodes, o.seed, observer_for);
  trace_file.close();

  if (o.json) {
    nlohmann::ordered_json j;
    j["map"] = maps.front().name;
    j["agents"] = o.agents;
    j["planner"] = controller->name();
    j["seed"] = o.seed;
    j.update(summary_json(summary));
    std::cout << j.dump() << "\n";
    return;
  }
  for (std::size_t e = 0; e < summary.episodes.size(); ++e) {
    const auto& r = summary.episodes[e];
    std::printf("episode %zu: steps %d, coverage %.2f %%, return %.2f, %s\n", e, r.steps, r.coverage, r.total_return,
                r.terminated ? "terminated" : "truncated");
  }
  std::printf("mean_coverage %.2f\nmean_steps %.2f\nsuccess_rate %.6f\nmean_return %.2f\nmean_reconfigurations %.2f\n",
              summary.mean_coverage, summary.mean_steps, summary.success_rate, summary.mean_return,
              summary.mean_reconfigurations);
}

}  // namespace

void adopt_policy_world(const nlohmann::json& trained, const CLI::App& command, const std::string& file, WorldFlags& f) {
  if (!trained.is_object()) return;
  const auto agree = [&](const std::string& what, bool given, const nlohmann::json& asked, const nlohmann::json& want) {
    if (given && asked != want) {
      throw UsageError(file + " was trained with " + what + " " + want.dump() + ", not " + asked.dump() +
                       " (leave the flag out to take the policy's)");
    }
  };
  const auto count = [&](const char* flag) { return command.count(flag) > 0; };
  if (trained.contains("agents")) {
    // Files without "neighbours" have the paper's layout. A policy of the team-invariant
    // layout acts for any team: a given --agents may differ from its own.
    const nlohmann::json neighbours = trained.value("neighbours", nlohmann::json(0));
    agree("--neighbours", count("--neighbours"), f.neighbours, neighbours);
    f.neighbours = neighbours.get<std::size_t>();
    if (!(f.neighbours > 0 && count("--agents"))) {
      agree("--agents", count("--agents"), f.agents, trained["agents"]);
      f.agents = trained["agents"].get<std::size_t>();
    }
  }
  if (trained.contains("mask")) {
    const std::string mode = trained["mask"].get<std::string>();
    agree("the mask", count("--mask") || count("--oracle-mask"),
          sm::mask_name(f.oracle_mask ? sm::MaskMode::oracle : f.mask ? sm::MaskMode::knowledge : sm::MaskMode::none),
          mode);
    f.mask = mode == "knowledge";
    f.oracle_mask = mode == "oracle";
  }
  if (trained.contains("window")) {
    agree("--window", count("--window"), f.window, trained["window"]);
    f.window = trained["window"].get<int>();
  }
  for (const auto& [flag, key, value] : {std::tuple{"--next-step", "next_step", &f.next_step},
                                         std::tuple{"--share-shapes", "share_shapes", &f.share_shapes}}) {
    if (!trained.contains(key)) continue;
    agree(flag, count(flag), *value, trained[key]);
    *value = trained[key].get<bool>();
  }
  if (trained.contains("agents")) {  // a file without "give_way" or "make_way" was trained without it
    for (const auto& [flag, key, value] : {std::tuple{"--give-way", "give_way", &f.give_way},
                                           std::tuple{"--make-way", "make_way", &f.make_way}}) {
      const nlohmann::json recorded = trained.value(key, nlohmann::json(false));
      agree(flag, count(flag), *value, recorded);
      *value = recorded.get<bool>();
    }
  }
  if (trained.contains("shape_set")) {
    const sm::ShapeSet recorded = sm::shape_set_from_json(trained["shape_set"], file + ": environment.shape_set");
    if (count("--shapes") && !(recorded == f.shapes)) {
      throw UsageError(file + " was trained with the shapes " + shape_names(recorded) +
                       (shape_names(recorded) == shape_names(f.shapes) ? " (with other footprints or transitions)" : "") +
                       ", not the --shapes file's " + shape_names(f.shapes) + " (leave --shapes out to take the policy's)");
    }
    f.shapes = recorded;
  } else if (trained.contains("shapes")) {
    // Files from before shape sets were recorded name their shapes only (the O/I set).
    nlohmann::json names = nlohmann::json::array();
    for (const sm::Shape& s : f.shapes.shapes()) names.push_back(s.name);
    if (trained["shapes"] != names) {
      throw UsageError(file + " was trained with the shapes " + trained["shapes"].dump() + ", not " + names.dump());
    }
  }
  if (trained.contains("fixed_shapes")) {
    agree("--fixed-shapes", count("--fixed-shapes"), f.fixed_shapes, trained["fixed_shapes"]);
    f.fixed_shapes = trained["fixed_shapes"].get<std::string>();
  }
}

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* c = app.add_subcommand("eval", "Run episodes with a planner and print steps, coverage and return");
  auto* map = c->add_option("--map", o->maps, "The map file (MovingAI format); several: each with the same seeds");
  c->add_option("--generated", o->generated,
                "Instead of --map: COUNT maps of the generator, SIZE x SIZE with seeds FIRST, FIRST + 1, ...")
      ->excludes(map);
  c->add_option("--agents", o->agents, "Number of robots (default: the policy's, else 2)")->check(CLI::Range(1, 64));
  c->add_option("--planner", o->planner,
                "Who acts: random (uniform actions), greedy (shape-aware BFS planner that sees the whole world) or "
                "plan (each robot follows its own next-step plan; needs --next-step)")
      ->check(CLI::IsMember({"random", "greedy", "plan"}));
  c->add_option("--policy", o->policy,
                "A trained policy (policy.ckpt of smorphi train): each robot acts on its own observation")
      ->excludes("--planner");
  c->add_flag("--sample", o->sample, "With --policy: draw actions from the policy instead of taking the most likely");
  c->add_option("--episodes", o->episodes, "Number of episodes")->required()->check(whole_number(true));
  c->add_option("--seed", o->seed, "Evaluation seed (episode e uses a seed derived from it)")
      ->required()
      ->check(whole_number(false));
  c->add_option("--trace", o->trace,
                "Write the JSON Lines trace; with several episodes FILE gets the episode number before its "
                "extension (run.jsonl -> run-0.jsonl, run-1.jsonl, ...)");
  auto* json = c->add_flag("--json", o->json, "Print one JSON object");
  auto* show = c->add_flag("--show", o->show, "Show each episode in the terminal, step by step");
  c->add_option("--show-delay", o->show_delay_ms, "Pause after each shown frame in ms (default 80 on a terminal, else 0)");
  add_world_flags(*c, *o);
  json->excludes(show);
  c->callback([o, c] {
    if (o->planner.empty() && o->policy.empty()) throw UsageError("--planner or --policy is required");
    if (!o->policy.empty()) adopt_policy_world(decpomdp::train::Policy::load(o->policy).environment(), *c, o->policy, *o);
    if (o->maps.empty() && o->generated.empty()) throw UsageError("--map or --generated is required");
    run_eval(*o);
  });
}

std::vector<sm::RobotOptions> parse_fixed_shapes(const std::string& list, std::size_t agents, const sm::ShapeSet& shapes) {
  std::vector<sm::RobotOptions> out;
  if (list.empty()) return out;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    sm::RobotOptions o;
    if (item != "-") {
      if (!shapes.find(item)) {
        throw UsageError("--fixed-shapes: unknown shape '" + item + "' (the shapes are " + shape_names(shapes) +
                         "; - for a reconfigurable robot; --shapes FILE for others)");
      }
      o.fixed_shape = item;
    }
    out.push_back(o);
  }
  if (!list.empty() && list.back() == ',') throw UsageError("--fixed-shapes: empty entry at the end");
  if (out.size() != agents) {
    throw UsageError("--fixed-shapes: " + std::to_string(out.size()) + " entries for " + std::to_string(agents) +
                     " agents (one per robot, - for a reconfigurable one)");
  }
  return out;
}

std::optional<std::vector<std::uint64_t>> split_numbers(const std::string& text, char separator) {
  std::vector<std::uint64_t> out;
  for (std::size_t start = 0;;) {
    const std::size_t end = text.find(separator, start);
    const std::string item = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (item.empty() || item.size() > 18 || item.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    out.push_back(std::stoull(item));
    if (end == std::string::npos) return out;
    start = end + 1;
  }
}

std::vector<NamedMap> generated_maps(const std::string& spec, const std::string& flag, const sm::ShapeSet& shapes) {
  const auto fail = [&] { return UsageError(flag + ": expected SIZE:FIRST:COUNT (e.g. 13:1001:20), got '" + spec + "'"); };
  const std::optional<std::vector<std::uint64_t>> parts = split_numbers(spec, ':');
  if (!parts || parts->size() != 3 || (*parts)[2] == 0 || (*parts)[2] > 10000) throw fail();
  const auto [size, first, count] = std::array{(*parts)[0], (*parts)[1], (*parts)[2]};
  if (size < 11 || size > 64) throw UsageError(flag + ": SIZE must be in 11..64, got " + std::to_string(size));
  std::vector<NamedMap> out;
  for (std::uint64_t k = 0; k < count; ++k) {
    sm::GeneratorOptions g;
    g.size = static_cast<int>(size);
    g.seed = first + k;
    out.push_back({"generated:" + std::to_string(g.size) + ":" + std::to_string(g.seed),
                   std::make_shared<const sm::MapData>(sm::generate_map(g), shapes)});
  }
  return out;
}

void add_shapes_flag(CLI::App& c, sm::ShapeSet& shapes) {
  c.add_option("--shapes", "The robots' shapes and transitions, a shape file (JSON, docs/smorphi.md; default: the "
                            "paper's O and I, plugins/smorphi/shapes/smorphi.json)")
      ->type_name("FILE")
      ->each([&shapes](const std::string& path) { shapes = sm::load_shape_set(path); });
}

std::string shape_names(const sm::ShapeSet& shapes) {
  std::string out;
  for (const sm::Shape& s : shapes.shapes()) out += (out.empty() ? "" : ", ") + s.name;
  return out;
}

void add_world_flags(CLI::App& c, WorldFlags& f) {
  add_shapes_flag(c, f.shapes);
  c.add_option("--fixed-shapes", f.fixed_shapes,
               "Comma-separated shape per robot for fixed-morphology robots (any shape of the set), - for a "
               "reconfigurable one (e.g. O,I)");
  auto* mask = c.add_flag("--mask", f.mask,
                          "The knowledge mask: forbid the actions a robot can know fail (known obstacles, the map's edge, "
                          "what it sees); unknown cells stay allowed");
  c.add_flag("--oracle-mask", f.oracle_mask,
             "Ablation: mask with the rules' check on the true state (knowledge no robot has)")
      ->excludes(mask);
  c.add_flag("--next-step", f.next_step,
             "Each observation also holds the robot's planned action: the first action of a shortest plan, on what "
             "the robot knows, to cover a known uncovered cell (an extension of the paper's observation)");
  c.add_flag("--share-shapes", f.share_shapes,
             "Robots share their shapes with their positions, and observe the others' (an extension)");
  c.add_flag("--give-way", f.give_way,
             "With --next-step --share-shapes: the robots plan in index order and each plan gives way to the plans "
             "before it (the cells they enter count as held), so two robots no longer both plan into one cell");
  c.add_flag("--make-way", f.make_way,
             "With --give-way: the robots without a plan step out of the way of the first robot that has a plan "
             "only if the others were not there (an extension)");
  c.add_option("--neighbours", f.neighbours,
               "Observe the K nearest other robots, relative to the robot, instead of every robot by index: the "
               "observation's length then depends on neither the team nor the map, and one policy serves every team "
               "(0: the paper's observation)")
      ->capture_default_str()
      ->check(CLI::Range(0, 63));
  c.add_option("--dynamic", f.dynamic, "Dynamic obstacles (default max(1, round(free cells / 60)))")
      ->check(whole_number(false));
  c.add_option("--max-steps", f.max_steps, "t_s (default 1000 + 50 (N - 2))")->check(whole_number(true));
  c.add_option("--window", f.window, "Observation window side")->capture_default_str()->check(CLI::Range(1, 64));
}

sm::WorldConfig world_config(const WorldFlags& flags) {
  if (flags.give_way && !(flags.next_step && flags.share_shapes)) {
    throw UsageError("--give-way needs --next-step and --share-shapes (the plans it orders, on shapes every robot knows)");
  }
  if (flags.make_way && !flags.give_way) {
    throw UsageError("--make-way needs --give-way (it makes way for the plans ordered by index)");
  }
  sm::WorldConfig config;
  config.robots = flags.agents;
  config.robot_options = parse_fixed_shapes(flags.fixed_shapes, flags.agents, flags.shapes);
  config.dynamic_obstacles = flags.dynamic;
  config.window = flags.window;
  config.next_step = flags.next_step;
  config.share_shapes = flags.share_shapes;
  config.give_way = flags.give_way;
  config.make_way = flags.make_way;
  config.neighbours = flags.neighbours;
  config.max_steps = flags.max_steps;
  config.mask = flags.oracle_mask ? sm::MaskMode::oracle : flags.mask ? sm::MaskMode::knowledge : sm::MaskMode::none;
  return config;
}

std::unique_ptr<sm::Controller> make_baseline(const std::string& name, const WorldFlags& flags,
                                             const std::string& option) {
  std::unique_ptr<sm::Controller> planner = sm::make_planner(name);
  if (!planner) throw UsageError(option + ": unknown planner '" + name + "' (known: random, greedy, plan)");
  if (name == "plan" && !flags.next_step) {
    throw UsageError(option + ": the planner 'plan' follows the robots' next-step plans, so it needs --next-step");
  }
  return planner;
}

nlohmann::json world_options_json(const WorldFlags& flags) {
  nlohmann::json names = nlohmann::json::array();
  for (const sm::Shape& s : flags.shapes.shapes()) names.push_back(s.name);
  nlohmann::json j{{"agents", flags.agents},
          {"fixed_shapes", flags.fixed_shapes},
          {"mask", sm::mask_name(world_config(flags).mask)},
          {"window", flags.window},
          {"next_step", flags.next_step},
          {"share_shapes", flags.share_shapes},
          {"max_steps", flags.max_steps ? nlohmann::json(*flags.max_steps) : nlohmann::json("default")},
          {"shapes", names}};
  if (flags.neighbours > 0) j["neighbours"] = flags.neighbours;  // absent: the paper's layout, as in older files
  if (flags.give_way) j["give_way"] = true;                       // absent: plans that do not give way
  if (flags.make_way) j["make_way"] = true;                       // absent: plans that do not make way
  // The paper's set is what a file without `shape_set` means, so its policies stay as they were.
  if (!(flags.shapes == sm::ShapeSet::smorphi())) j["shape_set"] = sm::shape_set_json(flags.shapes);
  return j;
}

}  // namespace smorphi_cli
