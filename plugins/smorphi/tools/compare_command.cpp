// smorphi compare --size N [--agents N] --algos mappo,ippo --seeds K [--steps N] [world flags] [--generated]
//                 [--preset NAME] [--set FIELD=VALUE]... [--fixed-shapes O,I] [--imitate ROUNDS ...] [--threads T]
//                 [--episodes E] [--eval-seed S] [--baselines greedy,random,plan] [--policy last|best]
//                 [--eval-maps test|validation|compare|generated:FIRST:COUNT] --out DIR [--runs RUNS] [--overwrite]
//
// Trains every algorithm with seeds 1..K (up to T runs at once, one thread each; a run's
// results do not depend on its thread count), into RUNS/<algo>/seed-<s> (RUNS = DIR
// unless given). A run folder that
// already holds a completed run with the same settings is reused, an unfinished one is
// resumed, so an interrupted comparison continues where it stopped. Then each run is
// evaluated on the unseen test maps of the size (or its validation, comparison or freshly
// generated maps; E episodes per map, random starts,
// dynamic obstacles, each robot on its own observation, sampled actions); run s uses the
// evaluation seed S + s - 1, and the baselines get the same K evaluation seeds as rows
// with K "runs". Per row and metric (coverage, steps, return) the score of a run on a map
// is its mean over the episodes; the table gives the mean and the interquartile mean over
// runs x maps, each with a 95 % stratified bootstrap interval (stats.hpp). Writes
// DIR/compare.json (the aggregates and every score), DIR/marl_eval.json (per-episode
// values in marl-eval's raw-data layout), DIR/curves.svg (learning curves: mean over
// seeds with 95 % bootstrap bands, and the performance profiles of coverage) and
// DIR/table.md (also printed), all through the library's train/compare.hpp.
//
// smorphi compare --size N [--agents N] --policies NAME=FILE,FILE,... [--policies ...] [world flags] [...]
//
// Trains nothing: each --policies row's files (policies trained elsewhere, e.g. by
// `smorphi train --mix`) are its runs, every row with the same number of them. Each file
// plays in the world it records, as `smorphi eval --policy` takes it (world flags left out
// take the file's, given ones must agree); the baselines play in the world of the flags.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <decpomdp/algorithm_names.hpp>
#include <decpomdp/smorphi/evaluate.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/world.hpp>
#include <decpomdp/train/compare.hpp>
#include <decpomdp/train/curves.hpp>
#include <decpomdp/train/interrupt.hpp>

#include "commands.hpp"
#include "processes.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;
namespace fs = std::filesystem;

// A learned row's run: the policy and the world it plays in.
struct Player {
  fs::path policy;
  WorldFlags world;
  std::uint64_t timesteps = 0;  // its training budget, 0 where not known
  // A --policies file as read once, so the world it plays in and the weights it plays with
  // are one file's; a trained run's policy is read when it plays.
  std::shared_ptr<const decpomdp::train::Policy> loaded;
};

// A row of `--policies`: policies trained elsewhere.
struct PolicyRow {
  std::string name;
  std::vector<Player> players;
};

struct CompareOptions {
  TrainOptions train;  // the settings every run shares (algo, seed and out are set per run)
  std::vector<PolicyRow> policy_rows;  // `--policies`: rows of trained policies instead of training
  std::vector<std::string> algos{"mappo", "ippo"};
  std::size_t seeds = 5;
  std::size_t episodes = 20;
  std::uint64_t eval_seed = 2024;
  std::vector<std::string> baselines{"greedy", "random"};
  std::string policy = "last";
  std::string eval_maps = "test";
  std::string out;
  std::string runs;  // where the training runs live (default: out)
};

// One row of the comparison: an algorithm (trained runs) or a baseline planner.
struct Row {
  std::string name;
  bool learned = false;
  std::vector<Player> players;  // per run (learned rows)
  // [run][map] -> that run's episodes on that map.
  std::vector<std::vector<std::vector<sm::EpisodeResult>>> episodes;
};

// Runs `task(i)` for i in [0, count) on up to `workers` threads; rethrows the first error
// after all threads have stopped.
void parallel_for(std::size_t count, std::size_t workers, const std::function<void(std::size_t)>& task) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    for (std::size_t i; (i = next++) < count;) {
      try {
        task(i);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        next = count;
      }
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t w = 1; w < std::min(workers, count); ++w) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

nlohmann::json read_json_file(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

// The keys of two JSON objects whose values differ, comma-separated (empty if none).
std::string differing_keys(const nlohmann::json& recorded, const nlohmann::json& wanted) {
  std::string keys;
  auto note = [&](const std::string& key) { keys += (keys.empty() ? "" : ", ") + key; };
  for (const auto& [key, value] : wanted.items()) {
    if (!recorded.is_object() || !recorded.contains(key) || recorded[key] != value) note(key);
  }
  if (recorded.is_object()) {
    for (const auto& [key, value] : recorded.items()) {
      if (!wanted.contains(key)) note(key);
    }
  }
  return keys;
}

// What to do with a run folder: reuse a completed run with the same settings, resume an
// unfinished one with the same settings, or start afresh (empty folder or --overwrite).
enum class RunState { fresh, resume, done };

RunState run_state(const TrainOptions& run) {
  const fs::path dir = run.out;
  if (!fs::exists(dir) || fs::is_empty(dir)) return RunState::fresh;
  const nlohmann::json recorded = read_json_file(dir / "config.json");
  const nlohmann::json wanted = run_description(run);
  std::string differs;
  if (recorded.is_null()) {
    differs = "config.json is missing or unreadable";
  } else {
    const nlohmann::json seed = recorded.contains("options") ? recorded["options"].value("seed", nlohmann::json()) : nullptr;
    const nlohmann::json config = recorded_config(run.algo, recorded);
    const nlohmann::json world = recorded.value("smorphi", nlohmann::json());
    if (recorded.value("algorithm", nlohmann::json()) != wanted["algorithm"]) differs = "algorithm differs";
    else if (seed != wanted["seed"]) differs = "seed differs";
    else if (config != wanted["config"]) differs = "hyperparameters differ: " + differing_keys(config, wanted["config"]);
    else if (world != wanted["smorphi"]) differs = "world settings differ: " + differing_keys(world, wanted["smorphi"]);
  }
  if (differs.empty()) {
    const nlohmann::json summary = read_json_file(dir / "summary.json");
    const bool completed = !summary.is_null() && summary.value("status", "") == "completed" &&
                           summary.value("timesteps", std::uint64_t{0}) >= run.steps &&
                           fs::exists(dir / "policy.ckpt") && fs::exists(dir / "policy-best.ckpt");
    return completed ? RunState::done : RunState::resume;
  }
  if (run.overwrite) return RunState::fresh;
  throw UsageError(dir.string() + " holds a run with other settings (" + differs +
                   "); pass --overwrite to train it again");
}

// The evaluation world on a map: a run's robots and world settings.
sm::World eval_world(const NamedMap& map, const WorldFlags& flags) {
  return sm::make_world(map.data, world_config(flags));
}

double metric_of(const sm::EpisodeResult& e, const std::string& metric) {
  if (metric == "success") return e.terminated ? 100.0 : 0.0;  // % of episodes at full coverage
  if (metric == "coverage") return e.coverage;
  if (metric == "steps") return e.steps;
  return e.total_return;
}

// The jobs that rank @p rank of @p ranks takes of @p count: every ranks-th from its own.
std::vector<std::size_t> share_of(std::size_t rank, std::size_t ranks, std::size_t count) {
  std::vector<std::size_t> jobs;
  for (std::size_t i = rank; i < count; i += ranks) jobs.push_back(i);
  return jobs;
}

// The episodes of some evaluation jobs (job = row * seeds + seed) as bytes, for rank 0
// (every rank runs the same program, so the records' layout is the same).
std::string pack_episodes(const std::vector<Row>& rows, std::size_t seeds, const std::vector<std::size_t>& jobs) {
  std::string bytes;
  const auto put = [&](const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); };
  for (std::size_t job : jobs) {
    for (const std::vector<sm::EpisodeResult>& map : rows[job / seeds].episodes[job % seeds]) {
      const std::uint64_t n = map.size();
      put(&n, sizeof n);
      put(map.data(), n * sizeof(sm::EpisodeResult));
    }
  }
  return bytes;
}

void unpack_episodes(const std::string& bytes, std::vector<Row>& rows, std::size_t seeds,
                     const std::vector<std::size_t>& jobs, std::size_t maps) {
  std::size_t at = 0;
  const auto get = [&](void* p, std::size_t n) {
    if (at + n > bytes.size()) throw std::runtime_error("compare: a rank's evaluation results are incomplete");
    std::memcpy(p, bytes.data() + at, n);
    at += n;
  };
  for (std::size_t job : jobs) {
    auto& run = rows[job / seeds].episodes[job % seeds];
    run.assign(maps, {});
    for (std::vector<sm::EpisodeResult>& map : run) {
      std::uint64_t n = 0;
      get(&n, sizeof n);
      map.resize(n);
      get(map.data(), n * sizeof(sm::EpisodeResult));
    }
  }
}

// "test-13_1" for test/13_1.map: the task's name in the JSON files.
std::string task_name(const fs::path& map) { return map.parent_path().filename().string() + "-" + map.stem().string(); }

void run_compare(CompareOptions o) {
  if (o.out.empty()) throw UsageError("--out is required");
  if (o.seeds == 0) throw UsageError("--seeds must be at least 1");
  if (o.episodes == 0) throw UsageError("--episodes must be at least 1");
  for (const std::string& a : o.algos) {
    if (std::ranges::find(decpomdp::algorithm_names, a) == decpomdp::algorithm_names.end()) {
      throw UsageError("--algos: unknown algorithm '" + a + "' (known: " + decpomdp::known_algorithms() + ")");
    }
  }
  for (const std::string& b : o.baselines) static_cast<void>(make_baseline(b, o.train, "--baselines"));
  const fs::path out = o.out;
  const fs::path runs_dir = o.runs.empty() ? out : fs::path(o.runs);
  std::vector<NamedMap> test_maps;  // loaded once, shared by every evaluation
  if (o.eval_maps.rfind("generated:", 0) == 0) {
    test_maps = generated_maps(std::to_string(o.train.size) + ":" + o.eval_maps.substr(10), "--eval-maps", o.train.shapes);
  } else {
    const sm::MapSet set = o.eval_maps == "compare"      ? sm::MapSet::comparison
                           : o.eval_maps == "validation" ? sm::MapSet::validation
                                                          : sm::MapSet::test;
    for (const fs::path& map : sm::shipped_maps(o.train.maps_dir, set, o.train.size)) {
      test_maps.push_back(
          {task_name(map), std::make_shared<const sm::MapData>(sm::load_map(map), o.train.shapes)});
    }
  }
  const std::size_t workers = std::max<std::size_t>(o.train.threads, 1);
  // Training evaluates on the size's validation maps: a size without them is refused here,
  // before any run folder is made.
  if (!o.algos.empty()) static_cast<void>(sm::shipped_maps(o.train.maps_dir, sm::MapSet::validation, o.train.size));

  // Training: every (algorithm, seed) run, up to `workers` at once.
  std::vector<TrainOptions> runs;
  for (const std::string& algo : o.algos) {
    for (std::size_t s = 1; s <= o.seeds; ++s) {
      TrainOptions t = o.train;
      t.algo = algo;
      t.seed = s;
      t.threads = 1;
      t.quiet = true;
      t.out = (runs_dir / algo / ("seed-" + std::to_string(s))).string();
      runs.push_back(std::move(t));
    }
  }
  // Under mpirun the runs and then the evaluations go round the ranks (each run on one
  // rank), and rank 0 gathers the results and writes everything.
  const std::size_t ranks = program::Processes::group().size(), rank = program::Processes::group().rank();
  std::vector<RunState> states;
  for (const TrainOptions& t : runs) states.push_back(run_state(t));
  program::Processes::barrier();  // every rank has seen the folders before any is written
  const auto share = [&](std::size_t count) { return share_of(rank, ranks, count); };
  const auto finished = [](const TrainOptions& t) -> TrainResult {
    const nlohmann::json summary = read_json_file(fs::path(t.out) / "summary.json");
    return {summary.value("status", "missing"), summary.value("timesteps", std::uint64_t{0}),
            summary.value("wall_seconds", 0.0), fs::path(t.out) / "policy.ckpt", fs::path(t.out) / "policy-best.ckpt",
            ""};
  };
  const decpomdp::train::InterruptGuard guard;  // outlives the runs' own guards
  std::mutex print_mutex;
  std::vector<TrainResult> trained(runs.size());
  const std::vector<std::size_t> my_runs = share(runs.size());
  parallel_for(my_runs.size(), workers, [&](std::size_t k) {
    const std::size_t i = my_runs[k];
    TrainOptions t = runs[i];
    if (states[i] == RunState::done) {
      trained[i] = finished(t);
      const std::lock_guard lock(print_mutex);
      std::cerr << "compare: " << t.algo << " seed " << t.seed << ": reusing the completed run in " << t.out << "\n";
      return;
    }
    if (decpomdp::train::InterruptGuard::interrupted()) return;
    if (states[i] == RunState::resume) t.resume = t.out;
    else t.overwrite = true;
    {
      const std::lock_guard lock(print_mutex);
      std::cerr << "compare: " << t.algo << " seed " << t.seed << ": "
                << (states[i] == RunState::resume ? "resuming" : "training") << " in " << t.out << "\n";
    }
    fs::create_directories(t.out);
    trained[i] = train_team(t);
    const std::lock_guard lock(print_mutex);
    std::fprintf(stderr, "compare: %s seed %llu: %s after %llu steps, %.0f s\n", t.algo.c_str(),
                 static_cast<unsigned long long>(t.seed), trained[i].status.c_str(),
                 static_cast<unsigned long long>(trained[i].timesteps), trained[i].wall_seconds);
  });
  if (ranks > 1) {
    program::Processes::barrier();  // every rank's runs are written
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (i % ranks != rank) trained[i] = finished(runs[i]);
    }
  }
  for (const TrainResult& r : trained) {
    if (r.status != "completed") {
      throw std::runtime_error("interrupted: the runs in " + runs_dir.string() +
                               " were checkpointed; run the same command again to continue");
    }
  }

  // Evaluation: each row's runs on every test map.
  std::vector<Row> rows;
  for (std::size_t a = 0; a < o.algos.size(); ++a) {
    Row& row = rows.emplace_back(Row{o.algos[a], true, {}, {}});
    for (std::size_t r = 0; r < o.seeds; ++r) {
      const TrainResult& run = trained[a * o.seeds + r];
      row.players.push_back({o.policy == "best" ? run.policy_best : run.policy, o.train, run.timesteps, nullptr});
    }
  }
  for (const PolicyRow& p : o.policy_rows) rows.push_back({p.name, true, p.players, {}});
  for (const std::string& b : o.baselines) rows.push_back({b, false, {}, {}});
  for (Row& row : rows) row.episodes.assign(o.seeds, {});
  const std::vector<std::size_t> my_jobs = share(rows.size() * o.seeds);
  parallel_for(my_jobs.size(), workers, [&](std::size_t k) {
    const std::size_t job = my_jobs[k];
    Row& row = rows[job / o.seeds];
    const std::size_t r = job % o.seeds;
    std::unique_ptr<sm::Controller> controller;
    if (row.learned) {
      const Player& player = row.players[r];
      controller = std::make_unique<sm::PolicyController>(
          player.loaded ? *player.loaded : decpomdp::train::Policy::load(player.policy), false);
    } else {
      controller = make_baseline(row.name, o.train, "--baselines");
    }
    for (const NamedMap& map : test_maps) {
      sm::World world = eval_world(map, row.learned ? row.players[r].world : o.train);
      row.episodes[r].push_back(sm::evaluate(world, *controller, o.episodes, o.eval_seed + r).episodes);
    }
  });
  if (ranks > 1) {
    const std::vector<std::string> texts = program::Processes::gather_texts(pack_episodes(rows, o.seeds, my_jobs));
    if (rank != 0) return;  // rank 0 writes the results
    for (std::size_t r = 1; r < ranks; ++r) {
      unpack_episodes(texts[r], rows, o.seeds, share_of(r, ranks, rows.size() * o.seeds), test_maps.size());
    }
  }

  // Aggregates, marl-eval data, table (train/compare.hpp).
  const std::vector<std::string> metrics{"success", "coverage", "steps", "return"};
  decpomdp::train::Comparison comparison;
  comparison.environment = "smorphi";
  comparison.metrics = {{"success", "success %"}, {"coverage", "coverage %"}, {"steps", "steps"}, {"return", "return"}};
  for (const NamedMap& m : test_maps) comparison.tasks.push_back(m.name);
  for (const Row& row : rows) {
    decpomdp::train::ComparisonRow& r = comparison.rows.emplace_back();
    r.name = row.name;
    r.learned = row.learned;
    for (const Player& p : row.players) r.timesteps.push_back(p.timesteps);
    for (const auto& run : row.episodes) {
      auto& tasks = r.episodes.emplace_back();
      for (const std::vector<sm::EpisodeResult>& map : run) {
        auto& values = tasks.emplace_back(metrics.size());
        for (std::size_t k = 0; k < metrics.size(); ++k) {
          for (const sm::EpisodeResult& e : map) values[k].push_back(metric_of(e, metrics[k]));
        }
      }
    }
  }
  nlohmann::ordered_json summary;
  summary["size"] = o.train.size;
  summary["agents"] = o.train.agents;
  summary["eval_maps"] = comparison.tasks;
  summary["episodes_per_map"] = o.episodes;
  summary["eval_seeds"] = {o.eval_seed, o.eval_seed + o.seeds - 1};
  if (o.policy_rows.empty()) summary["policy"] = o.policy;
  summary["confidence"] = comparison.confidence;
  summary["rows"] = decpomdp::train::comparison_rows_json(comparison);
  const std::string table = decpomdp::train::comparison_table(comparison);
  fs::create_directories(out);
  decpomdp::io::write_text_atomically(out / "compare.json", summary.dump(2) + "\n");
  decpomdp::io::write_text_atomically(out / "marl_eval.json", decpomdp::train::marl_eval_json(comparison).dump() + "\n");
  decpomdp::io::write_text_atomically(out / "table.md", table);

  std::vector<decpomdp::train::Curve> returns, coverage;
  for (std::size_t a = 0; a < o.algos.size(); ++a) {
    std::vector<fs::path> dirs;
    for (std::size_t r = 0; r < o.seeds; ++r) dirs.emplace_back(runs[a * o.seeds + r].out);
    returns.push_back(decpomdp::train::seed_band(o.algos[a], dirs, "mean_return", 10));
    coverage.push_back(decpomdp::train::seed_band(o.algos[a], dirs, "eval_sampled_mean_coverage", 1));
  }
  std::vector<decpomdp::train::Chart> charts;
  if (!o.algos.empty()) {
    charts.push_back({"training return (10-iteration mean)", "timesteps", returns});
    charts.push_back({"coverage % on the training maps (evaluation)", "timesteps", coverage});
  }
  charts.push_back(decpomdp::train::profile_chart(comparison, 1));
  decpomdp::train::write_charts_svg(out / "curves.svg", charts);
  std::cout << table << "files: " << (out / "compare.json").string() << ", " << (out / "marl_eval.json").string()
            << ", " << (out / "curves.svg").string() << ", " << (out / "table.md").string() << "\n";
}

std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> items;
  std::stringstream s(list);
  for (std::string item; std::getline(s, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

// A `--policies NAME=FILE,FILE,...` row: each file in the world it records, taken as
// `smorphi eval --policy` takes it, and its training budget from the summary.json beside it.
PolicyRow policy_row(const std::string& spec, const CLI::App& command, const WorldFlags& flags) {
  const std::size_t equals = spec.find('=');
  PolicyRow row;
  std::vector<std::string> files;
  if (equals != std::string::npos) {
    row.name = spec.substr(0, equals);
    files = split_list(spec.substr(equals + 1));
  }
  if (row.name.empty() || files.empty()) {
    throw UsageError("--policies: expected NAME=FILE,FILE,..., got '" + spec + "'");
  }
  for (const std::string& file : files) {
    Player& p = row.players.emplace_back(
        Player{file, flags, 0, std::make_shared<const decpomdp::train::Policy>(decpomdp::train::Policy::load(file))});
    adopt_policy_world(p.loaded->environment(), command, file, p.world);
    const nlohmann::json summary = read_json_file(p.policy.parent_path() / "summary.json");
    if (summary.is_object()) p.timesteps = summary.value("timesteps", std::uint64_t{0});
  }
  return row;
}

// The `--policies` rows of @p specs into @p o: rows of as many files (its seeds the
// comparison's runs), of names not taken, every file of the comparison's team (without
// --agents, the first file's).
void add_policy_rows(const std::vector<std::string>& specs, const CLI::App& command, CompareOptions& o) {
  for (const std::string& spec : specs) {
    PolicyRow row = policy_row(spec, command, o.train);
    const auto named = [&](const std::string& name) { return name == row.name; };
    if (std::ranges::any_of(o.policy_rows, [&](const PolicyRow& p) { return named(p.name); }) ||
        std::ranges::any_of(o.baselines, named)) {
      throw UsageError("--policies: the row name '" + row.name + "' is given twice");
    }
    if (!o.policy_rows.empty() && row.players.size() != o.policy_rows.front().players.size()) {
      throw UsageError("--policies: every row needs as many files (its runs) as the first: '" +
                       o.policy_rows.front().name + "' has " + std::to_string(o.policy_rows.front().players.size()) +
                       ", '" + row.name + "' has " + std::to_string(row.players.size()));
    }
    o.policy_rows.push_back(std::move(row));
  }
  if (o.policy_rows.empty()) return;
  o.seeds = o.policy_rows.front().players.size();
  if (command.count("--agents") == 0) o.train.agents = o.policy_rows.front().players.front().world.agents;
  for (const PolicyRow& row : o.policy_rows) {
    for (const Player& p : row.players) {
      if (p.world.agents != o.train.agents) {
        throw UsageError("--policies: " + p.policy.string() + " plays a team of " + std::to_string(p.world.agents) +
                         ", the comparison one of " + std::to_string(o.train.agents) +
                         " (every run plays the same team)");
      }
    }
  }
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  auto algos = std::make_shared<std::string>("mappo,ippo");
  auto baselines = std::make_shared<std::string>("greedy,random");
  o->train.steps = 3'000'000;
  CLI::App* c = app.add_subcommand("compare", "Train algorithms with several seeds and compare them on the test maps");
  c->add_option("--size", o->train.size,
                "Map size: its training and validation maps for training (shipped for 13, 16, 18 and 20), its test "
                "maps for evaluation")
      ->check(CLI::Range(11, 64))
      ->capture_default_str();
  c->add_option("--maps-dir", o->train.maps_dir, "Folder of the shipped maps (train/, test/, compare/)")
      ->capture_default_str();
  c->add_option("--agents", o->train.agents, "Number of robots")->capture_default_str()->check(CLI::Range(1, 64));
  c->add_option("--algos", *algos, "Comma-separated algorithms (mappo, ippo)")->capture_default_str();
  c->add_option("--seeds", o->seeds, "Training seeds per algorithm (1..K)")->capture_default_str()->check(whole_number(true));
  c->add_option("--steps", o->train.steps, "Training budget per run in joint steps")
      ->capture_default_str()
      ->check(whole_number(false));
  c->add_option("--preset", o->train.preset, "Hyperparameters: coverage, default or paper_table2")->capture_default_str();
  c->add_option("--set", o->train.set, "Override a hyperparameter, FIELD=VALUE (repeatable)");
  add_world_flags(*c, o->train);
  add_imitation_flags(*c, o->train);
  add_checkpoint_flag(*c, o->train);
  c->add_option("--eval-interval", o->train.eval_interval, "Evaluate on the training maps every this many iterations")
      ->capture_default_str()
      ->check(whole_number(false));
  c->add_option("--threads", o->train.threads, "Runs trained (and evaluated) at once")->capture_default_str()->check(whole_number(true));
  c->add_option("--episodes", o->episodes, "Evaluation episodes per test map and run")->capture_default_str()->check(whole_number(true));
  c->add_option("--eval-seed", o->eval_seed, "Evaluation seed of run 1 (run s uses this + s - 1)")
      ->capture_default_str()
      ->check(whole_number(false));
  c->add_option("--baselines", *baselines,
                "Comma-separated planners evaluated as rows (greedy, random, plan; empty: none)")
      ->capture_default_str();
  c->add_option("--policy", o->policy, "Which policy of each run: last or best")
      ->check(CLI::IsMember({"last", "best"}))
      ->capture_default_str();
  c->add_option("--eval-maps", o->eval_maps,
                "Evaluate on the test, validation or comparison maps of the size, or on generated:FIRST:COUNT (COUNT "
                "maps of the generator, seeds FIRST, FIRST + 1, ...)")
      ->check([](const std::string& v) -> std::string {
        if (v == "test" || v == "validation" || v == "compare" || v.rfind("generated:", 0) == 0) return {};
        return "expected test, validation, compare or generated:FIRST:COUNT, got '" + v + "'";
      })
      ->capture_default_str();
  c->add_flag("--generated", o->train.generated,
              "Train on a fresh generated map of the size every episode instead of the training maps");
  c->add_option("--out", o->out, "Comparison folder")->required();
  c->add_option("--runs", o->runs, "Folder of the training runs (default: --out), e.g. to evaluate them on other maps");
  c->add_flag("--overwrite", o->train.overwrite, "Train again runs whose folders hold other settings");
  auto policies = std::make_shared<std::vector<std::string>>();
  auto* policies_option =
      c->add_option("--policies", *policies,
                    "Instead of training: a row of trained policies, NAME=FILE,FILE,... (repeatable; every row with "
                    "as many files, its runs), each file in the world it records");
  for (const char* training : {"--algos", "--seeds", "--steps", "--preset", "--set", "--imitate", "--imitate-episodes",
                               "--imitate-epochs", "--imitate-replay", "--imitate-reconfigure-weight", "--teacher",
                               "--checkpoint-interval", "--eval-interval", "--policy", "--generated", "--runs",
                               "--overwrite"}) {
    policies_option->excludes(c->get_option(training));
  }
  c->callback([o, c, algos, baselines, policies] {
    CompareOptions options = *o;
    options.algos = policies->empty() ? split_list(*algos) : std::vector<std::string>();
    options.baselines = split_list(*baselines);
    if (options.algos.empty() && policies->empty()) throw UsageError("--algos: no algorithm given");
    add_policy_rows(*policies, *c, options);
    run_compare(std::move(options));
  });
}

}  // namespace smorphi_cli
