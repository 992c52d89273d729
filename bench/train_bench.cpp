// End-to-end training throughput: joint environment steps per second of PPO training
// (rollout collection with batched inference + the update), through train::Trainer.
//
//   train_bench [--env ring|goals|smorphi] [--agents N] [--size 13] [--next-step]
//               [--algorithm mappo|ippo] [--preset NAME] [--set field=value ...] [--threads 2]
//               [--iterations 5] [--warmup 1] [--repeats 5] [--seed 1]
//
// `ring` is the rendezvous ring of examples/ring.hpp (a Composed environment, 3 agents by
// default), `goals` the line-walking task of the learning tests (3 agents), `smorphi` the
// Smorphi world on the six training maps of `--size` with the action mask on, as
// `smorphi train --mask` trains it (2 robots and the `coverage` preset by default; with
// `--next-step` as the main job trains it). Each
// repeat runs `--iterations` training
// iterations after `--warmup` untimed ones, with no evaluation and no files written.
// Prints one JSON object: env_steps_per_s (joint steps, all environments; the median over
// the repeats), agent_steps_per_s, the share of time spent collecting, and the setup.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <decpomdp/mappo.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "ring.hpp"
#include "tasks.hpp"

namespace ppo = decpomdp::ppo;
namespace train = decpomdp::train;

namespace {

struct Measurement {
  double steps_per_s = 0.0;
  double collect_share = 0.0;
};

struct Setup {
  ppo::Config config;
  train::Options options;
  std::uint64_t iterations = 5;
  std::uint64_t warmup = 1;
};

template <class Learner, class Env>
Measurement measure(const std::vector<Env>& kinds, const Setup& s) {
  train::Trainer<Env, Learner> trainer(train::replicate(kinds, s.config.num_envs), {}, s.config, s.options);
  const std::uint64_t per_iteration = ppo::rollout_length(s.config) * s.config.num_envs;
  trainer.run(decpomdp::Budget{s.warmup * per_iteration});
  double collect = 0.0, total = 0.0;
  train::TrainerCallbacks callbacks;
  callbacks.on_iteration = [&](const ppo::IterationReport& r, const train::EvaluationResult*) {
    collect += r.collect_seconds;
    total += r.collect_seconds + r.update_seconds;
  };
  const auto start = std::chrono::steady_clock::now();
  trainer.run(decpomdp::Budget{(s.warmup + s.iterations) * per_iteration}, callbacks);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {static_cast<double>(s.iterations * per_iteration) / wall, total > 0 ? collect / total : 0.0};
}

// The world on each training map of a size, as `smorphi train --mask [--next-step]` builds it.
std::vector<decpomdp::smorphi::World> smorphi_worlds(int size, std::size_t agents, bool next_step) {
  namespace sm = decpomdp::smorphi;
  sm::WorldConfig config;
  config.robots = agents;
  config.mask = decpomdp::smorphi::MaskMode::knowledge;
  config.next_step = next_step;
  std::vector<sm::World> worlds;
  for (const auto& file :
       sm::shipped_maps(std::string(DECPOMDP_SOURCE_DIR) + "/plugins/smorphi/maps", sm::MapSet::training, size)) {
    worlds.push_back(sm::make_world(std::make_shared<const sm::MapData>(sm::load_map(file), sm::ShapeSet::smorphi()), config));
  }
  return worlds;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"End-to-end PPO training throughput (collection + update)"};
  std::string env_name = "ring", algorithm = "mappo", preset;
  std::vector<std::string> settings;
  std::size_t agents = 0, threads = 2;
  int size = 13;
  std::uint64_t seed = 1;
  int repeats = 5;
  Setup setup;
  app.add_option("--env", env_name, "ring (examples/ring.hpp), goals (the learning tests' task) or smorphi")
      ->check(CLI::IsMember({"ring", "goals", "smorphi"}));
  app.add_option("--agents", agents, "agents (default 3; smorphi: 2)")->check(CLI::PositiveNumber);
  app.add_option("--size", size, "smorphi: the size of the training maps")->check(CLI::IsMember({13, 16, 18, 20}));
  bool next_step = false;
  app.add_flag("--next-step", next_step, "smorphi: observations also hold each robot's planned action");
  app.add_option("--algorithm", algorithm, "mappo or ippo")->check(CLI::IsMember({"mappo", "ippo"}));
  app.add_option("--preset", preset, "hyperparameters: coverage, default or paper_table2 (default: default; smorphi: coverage)");
  app.add_option("--set", settings, "override a hyperparameter, field=value (repeatable)");
  app.add_option("--threads", threads, "worker threads")->check(CLI::PositiveNumber);
  app.add_option("--iterations", setup.iterations, "timed iterations per repeat")->check(CLI::PositiveNumber);
  app.add_option("--warmup", setup.warmup, "untimed iterations first");
  app.add_option("--repeats", repeats, "measurements (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "run seed");
  CLI11_PARSE(app, argc, argv);

  try {
    const bool smorphi = env_name == "smorphi";
    if (agents == 0) agents = smorphi ? 2 : 3;
    if (preset.empty()) preset = smorphi ? "coverage" : "default";
    setup.config = decpomdp::smorphi::training_preset(preset);
    for (const std::string& s : settings) {
      const auto eq = s.find('=');
      if (eq == std::string::npos) throw std::invalid_argument("--set expects field=value, got '" + s + "'");
      decpomdp::reflect::set_field(setup.config, s.substr(0, eq), s.substr(eq + 1));
    }
    ppo::validate(setup.config);
    setup.options.seed = seed;
    setup.options.threads = threads;
    setup.options.output_dir = "";  // write nothing
    setup.options.progress = train::ProgressMode::none;
    setup.options.eval_interval = 0;

    std::vector<Measurement> runs;
    for (int r = 0; r < repeats; ++r) {
      decpomdp::with_algorithm(algorithm, [&]<class A>(std::type_identity<A>) {
        if (env_name == "ring") {
          runs.push_back(measure<A>(std::vector{ring::make_env(agents)}, setup));
        } else if (env_name == "goals") {
          tasks::Goals goals;
          goals.agents = static_cast<int>(agents);
          runs.push_back(measure<A>(std::vector{goals}, setup));
        } else {
          runs.push_back(measure<A>(smorphi_worlds(size, agents, next_step), setup));
        }
      });
    }
    std::sort(runs.begin(), runs.end(),
              [](const Measurement& a, const Measurement& b) { return a.steps_per_s < b.steps_per_s; });
    const Measurement& median = runs[runs.size() / 2];
    std::vector<double> all;
    for (const Measurement& m : runs) all.push_back(m.steps_per_s);
    const nlohmann::json out = {
        {"env", env_name},
        {"size", env_name == "smorphi" ? nlohmann::json(size) : nlohmann::json(nullptr)},
        {"next_step", next_step},
        {"agents", agents},
        {"algorithm", algorithm},
        {"preset", preset},
        {"config", decpomdp::reflect::to_json(setup.config)},
        {"threads", threads},
        {"iterations", setup.iterations},
        {"steps_per_iteration", ppo::rollout_length(setup.config) * setup.config.num_envs},
        {"repeats", repeats},
        {"env_steps_per_s", median.steps_per_s},
        {"agent_steps_per_s", median.steps_per_s * static_cast<double>(agents)},
        {"collect_share", median.collect_share},
        {"env_steps_per_s_all", all},
    };
    std::printf("%s\n", out.dump().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "train_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
