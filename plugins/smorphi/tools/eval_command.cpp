// smorphi eval --map FILE --agents N (--planner random|greedy | --policy FILE) [--fixed-shapes O,I] [--dynamic K]
//              --episodes E --seed S [--trace FILE] [--json] [--show] [...]
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <decpomdp/smorphi/evaluate.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/render.hpp>
#include <decpomdp/smorphi/trace.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "commands.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;

struct EvalOptions : WorldFlags {
  std::string map;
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
  if (o.planner == "random") return std::make_unique<sm::RandomController>();
  if (o.planner == "greedy") return std::make_unique<sm::GreedyController>();
  throw UsageError("--planner: unknown planner '" + o.planner + "'");
}

void run_eval(const EvalOptions& o) {
  if (o.episodes == 0) throw UsageError("--episodes must be at least 1");
  auto map = std::make_shared<const sm::MapData>(sm::load_map(o.map), sm::ShapeSet::smorphi());
  const sm::MapReport report = map->report();
  if (report.uncoverable > 0) {
    std::cerr << "smorphi: warning: " << o.map << ": " << report.uncoverable << " of " << report.free
              << " free cells are not coverable (coverage counts the " << report.coverable << " coverable ones)\n";
  }
  sm::World world = sm::make_world(map, world_config(o, map->shapes()));
  std::unique_ptr<sm::Controller> controller = make_controller(o);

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
    j["map"] = o.map;
    j["agents"] = o.agents;
    j["planner"] = controller->name();
    j["seed"] = o.seed;
    nlohmann::ordered_json episodes = nlohmann::ordered_json::array();
    for (const auto& r : summary.episodes) {
      nlohmann::ordered_json e;
      e["steps"] = r.steps;
      e["coverage"] = r.coverage;
      e["return"] = r.total_return;
      e["terminated"] = r.terminated;
      episodes.push_back(std::move(e));
    }
    j["episodes"] = std::move(episodes);
    j["mean_coverage"] = summary.mean_coverage;
    j["mean_steps"] = summary.mean_steps;
    j["success_rate"] = summary.success_rate;
    j["mean_return"] = summary.mean_return;
    std::cout << j.dump() << "\n";
    return;
  }
  for (std::size_t e = 0; e < summary.episodes.size(); ++e) {
    const auto& r = summary.episodes[e];
    std::printf("episode %zu: steps %d, coverage %.2f %%, return %.2f, %s\n", e, r.steps, r.coverage, r.total_return,
                r.terminated ? "terminated" : "truncated");
  }
  std::printf("mean_coverage %.2f\nmean_steps %.2f\nsuccess_rate %.3f\nmean_return %.2f\n", summary.mean_coverage,
              summary.mean_steps, summary.success_rate, summary.mean_return);
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* c = app.add_subcommand("eval", "Run episodes with a planner and print steps, coverage and return");
  c->add_option("--map", o->map, "The map file (MovingAI format)")->required();
  c->add_option("--agents", o->agents, "Number of robots")->required()->check(CLI::Range(1, 64));
  c->add_option("--planner", o->planner, "Who acts: random (uniform actions) or greedy (shape-aware BFS planner)")
      ->check(CLI::IsMember({"random", "greedy"}));
  c->add_option("--policy", o->policy,
                "A trained policy (policy.ckpt of smorphi train): each robot acts on its own observation")
      ->excludes("--planner");
  c->add_flag("--sample", o->sample, "With --policy: draw actions from the policy instead of taking the most likely");
  c->add_option("--fixed-shapes", o->fixed_shapes,
                "Comma-separated shape per robot for fixed-morphology robots, - for a reconfigurable one (e.g. O,I)");
  c->add_option("--dynamic", o->dynamic, "Dynamic obstacles (default max(1, round(free cells / 60)))")
      ->check(whole_number(false));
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
  c->add_flag("--mask", o->mask, "Turn the action mask on (the random planner then picks among allowed actions)");
  c->add_option("--window", o->window, "Observation window side")->capture_default_str()->check(CLI::Range(1, 64));
  c->add_flag("--next-step", o->next_step, next_step_help);
  c->add_option("--max-steps", o->max_steps, "t_s (default 1000 + 50 (N - 2))")->check(whole_number(true));
  json->excludes(show);
  c->callback([o] {
    if (o->planner.empty() && o->policy.empty()) throw UsageError("--planner or --policy is required");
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
        throw UsageError("--fixed-shapes: unknown shape '" + item + "' (use a shape name or - for a reconfigurable robot)");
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

sm::WorldConfig world_config(const WorldFlags& flags, const sm::ShapeSet& shapes) {
  sm::WorldConfig config;
  config.robots = flags.agents;
  config.robot_options = parse_fixed_shapes(flags.fixed_shapes, flags.agents, shapes);
  config.dynamic_obstacles = flags.dynamic;
  config.window = flags.window;
  config.next_step = flags.next_step;
  config.max_steps = flags.max_steps;
  config.action_mask = flags.mask;
  return config;
}

}  // namespace smorphi_cli
