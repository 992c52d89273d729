// smorphi train [--map FILE | --size 13|16|18|20 [--generated]] [--agents N] [--algo mappo|ippo|vdn|qmix]
//               [--preset NAME] [--set FIELD=VALUE]... [--steps N] [--threads T] [--seed S]
//               [world flags] [--imitate ROUNDS [--imitate-episodes E] [--imitate-epochs K] [--imitate-replay R]
//               [--imitate-reconfigure-weight W] | --start-from POLICY] [--mix SIZE:ROBOTS,...
//               [--mix-schedule interleaved|stages]] [--time-limit S]
//               --out DIR [--resume DIR | --overwrite]
//
// Trains on the training maps of a size (one world per map, repeated over the workers;
// random starts and dynamic obstacles as the spec says) or, with --generated, on a fresh
// generated map of the size every episode, and evaluates on the validation maps of the
// size now and then (with --map: on that map); the test maps stay unseen. With --imitate,
// DAgger rounds from the greedy planner first teach the actors (imitation.csv: a row per
// round) and PPO starts from them (--set actor_warmup=K holds the actor while the critic
// learns its values for K iterations); with --start-from, PPO starts from a policy file and
// trains its network as it is. With --mix, one policy of the team-invariant observation
// trains on generated maps of several settings (DAgger rounds mix them or, with
// --mix-schedule stages, take them in turn, smallest first for a curriculum; PPO iterations
// take them in turn). Writes the trainer's files (config.json with a "smorphi" section added,
// progress.csv, timing.csv, summary.json, checkpoints/, policy.ckpt = the last policy, which
// records the world options) plus policy-best.ckpt (the best evaluation: highest
// coverage with sampled actions, then return; a greedy policy often loops in place where a
// sampled one moves on) and curves.svg (mean training return and episode length
// against timesteps).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include <decpomdp/algorithms.hpp>
#include <decpomdp/mappo.hpp>
#include <decpomdp/smorphi/generator.hpp>
#include <decpomdp/smorphi/imitation.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/shape_file.hpp>
#include <decpomdp/smorphi/world.hpp>
#include <decpomdp/train/curves.hpp>

#include "commands.hpp"
#include "processes.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;
namespace fs = std::filesystem;

double coverage_of(const decpomdp::ppo::EpisodeStats& s) {
  for (std::size_t m = 0; m < s.metric_count; ++m) {
    if (std::string(s.metrics[m].name) == "coverage") return s.metrics[m].value;
  }
  return 0.0;
}

std::vector<fs::path> training_maps(const TrainOptions& o) {
  if (!o.map.empty()) return {fs::path(o.map)};
  if (o.generated) return {};
  return sm::shipped_maps(o.maps_dir, sm::MapSet::training, o.size);
}

// The maps of the evaluations during training, which choose policy-best.ckpt.
std::vector<fs::path> validation_maps(const TrainOptions& o) {
  if (!o.map.empty()) return {fs::path(o.map)};
  return sm::shipped_maps(o.maps_dir, sm::MapSet::validation, o.size);
}

std::shared_ptr<const sm::MapData> analysed(const fs::path& p, const sm::ShapeSet& shapes) {
  return std::make_shared<const sm::MapData>(sm::load_map(p), shapes);
}

// --start-from: the actors of a policy file trained in this world (a team-invariant policy
// of any team), for this run's team.
decpomdp::ppo::Actors starting_actors(const TrainOptions& o) {
  const decpomdp::train::Policy policy = decpomdp::train::Policy::load(o.start_from);
  nlohmann::json recorded = policy.environment(), now = world_options_json(o);
  if (o.neighbours > 0 && recorded.is_object()) recorded["agents"] = now["agents"];  // acts for any team
  const std::string changed = decpomdp::train::first_difference(recorded, now);
  if (!changed.empty()) {
    throw UsageError("--start-from: " + o.start_from + " was trained in another world (" + changed +
                     "); give the world flags it was trained with");
  }
  const decpomdp::ppo::Actors& actors = policy.actors();
  return actors.spaces().agents == o.agents || !actors.serves_any_team() ? actors : actors.for_team(o.agents);
}

// What a run of algorithm A starts from: --start-from's actors where A takes them, none
// otherwise. A run reads the file once, so the network its configuration takes and the
// weights it starts from are one file's even if the file is replaced meanwhile.
template <class A>
std::optional<decpomdp::ppo::Actors> run_start(const TrainOptions& o) {
  if constexpr (decpomdp::StartsFromActors<A>) {
    if (!o.start_from.empty()) return starting_actors(o);
  }
  return std::nullopt;
}

// The hyperparameters of algorithm A: PPO's from --preset, VDN's and QMIX's the library's
// defaults (--preset applies to PPO only); then the --set overrides, and an encoder
// (conv_filters) reads the window's planes unless conv_planes says otherwise. With
// --start-from, PPO trains the start file's network (@p start) as it is: its shape is taken
// from the file, and a --set that changes it is refused.
template <class A>
typename A::config_type training_config(const TrainOptions& o, const std::optional<decpomdp::ppo::Actors>& start) {
  typename A::config_type config;
  if constexpr (std::is_same_v<typename A::config_type, decpomdp::ppo::Config>) {
    try {
      config = sm::training_preset(o.preset);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--preset: ") + e.what());
    }
    if (start) config = decpomdp::ppo::with_network_of(config, *start);
  } else if (o.preset != TrainOptions{}.preset) {
    throw UsageError("--preset applies to mappo and ippo only, not " + o.algo);
  }
  for (const std::string& item : o.set) {
    try {
      decpomdp::reflect::apply_setting(config, item);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--set ") + e.what());
    }
  }
  if constexpr (std::is_same_v<typename A::config_type, decpomdp::ppo::Config>) {
    if (config.conv_filters > 0 && config.conv_planes.empty()) {  // the encoder reads the window's planes
      const auto side = static_cast<std::size_t>(o.window);
      config.conv_planes = {sm::window_planes, side, side};
    }
    if (start) {
      const nlohmann::json file_network = decpomdp::reflect::to_json(decpomdp::ppo::with_network_of(config, *start));
      const std::string changed = decpomdp::train::first_difference(file_network, decpomdp::reflect::to_json(config));
      if (!changed.empty()) {
        throw UsageError("--set: --start-from " + o.start_from + " trains the file's network as it is (" + changed +
                         "): leave that setting out");
      }
    }
  }
  return config;
}

// The "smorphi" section of config.json: what the world was.
nlohmann::json world_section(const TrainOptions& o) {
  nlohmann::json s;
  s["maps"] = nlohmann::json::array();
  for (const fs::path& p : training_maps(o)) s["maps"].push_back(p.string());
  if (o.generated) s["maps"] = "generated:" + std::to_string(o.size);
  s["validation_maps"] = nlohmann::json::array();
  for (const fs::path& p : validation_maps(o)) s["validation_maps"].push_back(p.string());
  s["agents"] = o.agents;
  s["fixed_shapes"] = o.fixed_shapes;
  s["mask"] = sm::mask_name(world_config(o).mask);
  s["window"] = o.window;
  s["next_step"] = o.next_step;
  s["share_shapes"] = o.share_shapes;
  if (o.give_way) s["give_way"] = true;  // absent in older runs, which resume as before
  if (o.make_way) s["make_way"] = true;
  if (!(o.shapes == sm::ShapeSet::smorphi())) s["shapes"] = sm::shape_set_json(o.shapes);
  s["dynamic_obstacles"] = o.dynamic ? nlohmann::json(*o.dynamic) : nlohmann::json("default");
  s["max_steps"] = o.max_steps ? nlohmann::json(*o.max_steps) : nlohmann::json("default");
  s["preset"] = o.preset;
  s["steps"] = o.steps;
  if (o.imitate > 0) {
    s["imitation"] = {{"teacher", o.teacher},
                      {"rounds", o.imitate},
                      {"episodes", o.imitate_episodes},
                      {"epochs", o.imitate_epochs}};
    if (o.imitate_replay > 0) s["imitation"]["replay"] = o.imitate_replay;  // absent: older runs resume as before
    if (o.imitate_reconfigure_weight != 1.0) s["imitation"]["reconfigure_weight"] = o.imitate_reconfigure_weight;
  }
  if (!o.mix.empty()) s["mix"] = o.mix;  // absent: one setting, as in older runs
  if (o.mix_schedule != TrainOptions{}.mix_schedule) s["mix_schedule"] = o.mix_schedule;  // absent: interleaved
  if (!o.start_from.empty()) s["start_from"] = o.start_from;
  s["time_limit"] = o.time_limit;
  return s;
}

// DAgger from the teacher (--teacher) on the training worlds, then PPO starts from the student;
// imitation.csv gets a row per round.
// Spread, every process computes the same rounds (the fit is not split) and rank 0 writes.
template <class Trainer>
void imitate(const TrainOptions& o, const std::vector<sm::World>& worlds, Trainer& trainer, bool writer) {
  decpomdp::ppo::Actors student = trainer.learner().actors();
  if (!o.mix.empty() && !student.serves_any_team()) {
    throw UsageError("--mix: one policy for every team shares one network without agent ids (leave "
                     "share_parameters and agent_id at their defaults)");
  }
  sm::DaggerOptions dagger;
  dagger.rounds = o.imitate;
  dagger.episodes = o.imitate_episodes;
  dagger.fit.epochs = o.imitate_epochs;
  dagger.replay = o.imitate_replay;
  dagger.reconfigure_weight = o.imitate_reconfigure_weight;
  dagger.teacher_kind = o.teacher == "plans" ? sm::TeacherKind::plans : sm::TeacherKind::greedy;
  if (o.mix_schedule == "stages") dagger.schedule = sm::DaggerOptions::Schedule::stages;
  dagger.fit.sequence_length = trainer.config().recurrent_chunk;  // a recurrent student learns from sequences as PPO does
  decpomdp::ThreadPool pool(o.threads);
  trainer.prepare_output();
  std::ofstream csv;
  if (writer) csv.open(fs::path(o.out) / "imitation.csv");
  csv << "round,teacher_share,samples,unlearnable,success_rate,mean_steps,loss,accuracy\n";
  sm::dagger(worlds, student, dagger, decpomdp::SeedTree{o.seed}.child("imitation").seed(), pool,
             [&](const sm::DaggerReport& r) {
               char line[256];
               std::snprintf(line, sizeof line, "%zu,%g,%zu,%zu,%g,%g,%.6f,%.6f\n", r.round, r.teacher_share,
                             r.samples, r.unlearnable, r.success_rate, r.mean_steps, r.fit.loss, r.fit.accuracy);
               csv << line << std::flush;  // a row per round, kept if the run is killed later
               if (!o.quiet && writer) {
                 std::printf("imitation round %zu: teacher share %g, %zu samples, episodes %.0f %% full in %.1f steps, "
                             "loss %.4f, accuracy %.3f\n",
                             r.round, r.teacher_share, r.samples, 100.0 * r.success_rate, r.mean_steps, r.fit.loss,
                             r.fit.accuracy);
                 std::fflush(stdout);
               }
             });
  trainer.start_from(student);
}

// The worlds of --mix: one generating world per setting (its own map, generated too, only
// fixes the size), every option but the team's size the run's.
std::vector<sm::World> mix_worlds(const TrainOptions& o) {
  std::vector<sm::World> out;
  for (const TeamSetting& setting : parse_mix(o.mix)) {
    sm::GeneratorOptions generate;
    generate.size = setting.size;
    TrainOptions team = o;
    team.agents = setting.robots;
    sm::WorldConfig config = world_config(team);
    config.generate = generate;
    out.push_back(sm::make_world(std::make_shared<const sm::MapData>(sm::generate_map(generate), o.shapes), config));
  }
  return out;
}

// A --mix run trains one policy of the team-invariant observation on generated maps of
// every setting: DAgger rounds mix the settings episode by episode, PPO iterations take
// them in turn (train::Trainer::rotate_over), the run's own setting first.
void check_mix(const TrainOptions& o) {
  const auto refuse = [](const std::string& why) { throw UsageError("--mix: " + why); };
  if (!o.generated) refuse("trains on generated maps: give --generated");
  if (o.imitate == 0 && o.steps == 0)
    refuse("has nothing to train: give --imitate ROUNDS, a PPO budget --steps N, or both");
  const std::vector<TeamSetting> mix = parse_mix(o.mix);
  const auto same_team = [&](const TeamSetting& s) { return s.robots == mix.front().robots; };
  // The paper's layout has a slot per other robot, so only a mix of one team size can keep it.
  if (o.neighbours == 0 && !std::all_of(mix.begin(), mix.end(), same_team))
    refuse("teams of several sizes need the team-invariant observation: give --neighbours K");
  if (!o.fixed_shapes.empty()) refuse("takes reconfigurable robots only (--fixed-shapes names one shape per robot)");
  if (!o.resume.empty() && o.steps == 0) refuse("DAgger alone cannot be resumed (it holds no PPO state to continue)");
  if (o.mix_schedule == "stages" && (o.imitate == 0 || o.steps > 0))
    throw UsageError("--mix-schedule stages orders DAgger rounds only: give --imitate ROUNDS and --steps 0");
}

// The training worlds of the other settings of --mix, each replicated over the workers.
std::vector<std::vector<sm::World>> other_teams(const TrainOptions& o, std::size_t num_envs) {
  std::vector<std::vector<sm::World>> teams;
  const std::vector<TeamSetting> settings = parse_mix(o.mix);
  const std::vector<sm::World> worlds = mix_worlds(o);
  for (std::size_t k = 0; k < settings.size(); ++k) {
    if (settings[k].size == o.size && settings[k].robots == o.agents) continue;  // the run's own
    teams.push_back(decpomdp::train::replicate(std::vector<sm::World>{worlds[k]}, num_envs));
  }
  return teams;
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

// A resumed run must keep the world it was trained in (config.json's "smorphi" section);
// the trainer itself checks the hyperparameters, the seed and the environments' contents.
void check_same_world(const TrainOptions& o) {
  const fs::path run = decpomdp::train::run_folder_of(o.resume);
  if (!fs::exists(run / "config.json")) return;  // a checkpoint without its run folder
  const nlohmann::json recorded = read_json(run / "config.json");
  if (!recorded.contains("smorphi")) return;
  auto world = [](nlohmann::json section) {  // the budget may grow on a resume
    for (const char* budget : {"steps", "time_limit"}) section.erase(budget);
    return section;
  };
  const std::string changed = decpomdp::train::first_difference(world(recorded.at("smorphi")), world(world_section(o)));
  if (!changed.empty()) {
    throw UsageError("--resume: " + run.string() + " was trained in another world (" + changed +
                     "); give the options it was trained with");
  }
}

}  // namespace

nlohmann::json recorded_config(const std::string& algo, const nlohmann::json& recorded) {
  const nlohmann::json config = recorded.value("config", nlohmann::json());
  if (!config.is_object()) return nullptr;
  nlohmann::json out = decpomdp::with_any_algorithm(algo, []<class A>(std::type_identity<A>) {
    return decpomdp::reflect::to_json(typename A::config_type{});
  });
  out.update(config);
  return out;
}

nlohmann::json run_description(const TrainOptions& o) {
  return {{"algorithm", o.algo},
          {"seed", o.seed},
          {"config", decpomdp::with_any_algorithm(o.algo, [&]<class A>(std::type_identity<A>) {
             return decpomdp::reflect::to_json(training_config<A>(o, run_start<A>(o)));
           })},
          {"smorphi", world_section(o)}};
}

TrainResult train_team(const TrainOptions& o, decpomdp::distributed::Group& group) {
  const bool writer = group.rank() == 0;
  if (o.out.empty()) throw UsageError("--out is required");
  if (o.imitate == 0 && (o.teacher != "greedy" || o.imitate_reconfigure_weight != 1.0)) {
    throw UsageError(std::string(o.teacher != "greedy" ? "--teacher labels" : "--imitate-reconfigure-weight weighs") +
                     " DAgger rounds: give --imitate ROUNDS");
  }
  if (!o.mix.empty()) {
    check_mix(o);
  } else if (o.mix_schedule != TrainOptions{}.mix_schedule) {
    throw UsageError("--mix-schedule orders the settings of --mix: give --mix SIZE:ROBOTS,...");
  }
  std::vector<sm::World> evaluation_worlds;
  for (const fs::path& p : validation_maps(o)) {
    evaluation_worlds.push_back(sm::make_world(analysed(p, o.shapes), world_config(o)));
  }
  std::vector<sm::World> worlds;
  if (o.generated) {
    // The world's own map only fixes the size and the shapes: every episode draws a new one.
    sm::GeneratorOptions generate;
    generate.size = o.size;
    sm::WorldConfig config = world_config(o);
    config.generate = generate;
    worlds.push_back(sm::make_world(analysed(validation_maps(o).front(), o.shapes), config));
  }
  for (const fs::path& p : training_maps(o)) {
    worlds.push_back(sm::make_world(analysed(p, o.shapes), world_config(o)));
  }

  decpomdp::train::Options options;
  options.seed = o.seed;
  options.threads = o.threads;
  options.output_dir = o.out;
  options.overwrite = o.overwrite;
  options.progress = o.quiet || !writer ? decpomdp::train::ProgressMode::none : decpomdp::train::ProgressMode::lines;
  options.eval_interval = o.eval_interval;
  options.checkpoint_interval = o.checkpoint_interval;
  options.eval_episodes = o.eval_episodes;

  const fs::path dir = o.out;
  TrainResult result;
  decpomdp::with_any_algorithm(o.algo, [&]<class A>(std::type_identity<A>) {
    const std::optional<decpomdp::ppo::Actors> starting = run_start<A>(o);
    const typename A::config_type config = training_config<A>(o, starting);
    decpomdp::train::Trainer<sm::World, A> trainer(decpomdp::train::replicate(worlds, config.num_envs),
                                                   evaluation_worlds, config, options);
    if constexpr (decpomdp::SpreadsOver<A>) {
      trainer.spread_over(group);
    } else if (group.size() > 1) {
      throw UsageError(o.algo + " runs in one process only (start it without mpirun)");
    }
    if (!o.mix.empty() && o.steps > 0) {
      if constexpr (decpomdp::TrainsTeams<A, sm::World>) {
        try {
          trainer.rotate_over(other_teams(o, config.num_envs));
        } catch (const std::invalid_argument& e) {
          throw UsageError(std::string("--mix: ") + e.what());
        }
      } else {
        throw UsageError("--mix: PPO across teams (--steps N) works with ippo, not " + o.algo);
      }
    }
    trainer.describe_environment(world_options_json(o));
    // policy-best.ckpt: the best sampled coverage, the sampled return breaking ties.
    trainer.rank_evaluations_by([](const decpomdp::train::EvaluationResult& e, const decpomdp::train::EvaluationResult& best) {
      const double c = coverage_of(e.sampled);
      const double b = coverage_of(best.sampled);
      return c > b || (c == b && e.sampled.mean_return > best.sampled.mean_return);
    });
    trainer.describe_run("smorphi", world_section(o));  // config.json says what the world was from the start
    trainer.summarise_with([&](const decpomdp::train::Summary& s, nlohmann::json& j) {
      j["best_sampled_coverage"] = s.best ? coverage_of(s.best->sampled) : 0.0;
      j["policy_best"] = (dir / "policy-best.ckpt").string();
    });
    if (!o.resume.empty()) {
      check_same_world(o);
      trainer.resume(o.resume);
    } else if (o.imitate > 0 || !o.start_from.empty()) {
      if constexpr (decpomdp::StartsFromActors<A>) {
        if (o.imitate > 0) {
          imitate(o, o.mix.empty() ? worlds : mix_worlds(o), trainer, writer);
        } else {
          try {
            trainer.start_from(*starting);
          } catch (const std::invalid_argument& e) {
            throw UsageError("--start-from: " + o.start_from + ": " + e.what());
          }
        }
      } else {
        throw UsageError(std::string(o.imitate > 0 ? "--imitate" : "--start-from") +
                         " trains a PPO actor: it works with mappo and ippo only, not " + o.algo);
      }
      if (!evaluation_worlds.empty()) trainer.record_evaluation();  // the starting policy is a candidate too
    }
    // With a time limit, train in slices of ten iterations and stop after the first slice
    // that ends past the limit (the run is then reproducible only up to where it stopped).
    decpomdp::train::Summary summary;
    const auto start = std::chrono::steady_clock::now();
    std::uint64_t slice = 10 * config.num_envs;  // ten iterations' steps
    if constexpr (std::is_same_v<typename A::config_type, decpomdp::ppo::Config>) {
      slice *= decpomdp::ppo::rollout_length(config);
    } else {
      slice *= config.steps;
    }
    for (std::uint64_t target = o.time_limit > 0 ? slice : o.steps;; target += slice) {
      summary = trainer.run(decpomdp::Budget{std::min(target, o.steps)});
      double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      group.broadcast(elapsed);  // rank 0's clock: every process stops at the same slice
      if (summary.status != "completed" || summary.timesteps >= o.steps || elapsed >= o.time_limit) break;
    }
    const double best_coverage = summary.best ? coverage_of(summary.best->sampled) : 0.0;
    if (writer) {
      if (!fs::exists(dir / "policy-best.ckpt")) trainer.policy().save(dir / "policy-best.ckpt");  // no evaluation maps
      decpomdp::train::write_charts_svg(
          dir / "curves.svg",
          {{"mean episode return", "timesteps", {decpomdp::train::progress_column(dir / "progress.csv", "mean_return")}},
           {"mean episode length", "timesteps", {decpomdp::train::progress_column(dir / "progress.csv", "mean_length")}}});
    }

    char line[512];
    std::string report;
    std::snprintf(line, sizeof line, "status: %s\ntimesteps: %llu\nwall_seconds: %.1f\n", summary.status.c_str(),
                  static_cast<unsigned long long>(summary.timesteps), summary.wall_seconds);
    report += line;
    if (summary.evaluation) {
      std::snprintf(line, sizeof line,
                    "last evaluation: greedy coverage %.2f %%, sampled coverage %.2f %%, sampled length %.1f\n",
                    coverage_of(summary.evaluation->greedy), coverage_of(summary.evaluation->sampled),
                    summary.evaluation->sampled.mean_length);
      report += line;
    }
    if (summary.best) {
      std::snprintf(line, sizeof line, "best evaluation: sampled coverage %.2f %% after iteration %llu\n", best_coverage,
                    static_cast<unsigned long long>(summary.best_iteration));
      report += line;
    }
    report += ("policy: " + (dir / "policy.ckpt").string() + "\nbest policy: " +
                      (dir / "policy-best.ckpt").string() + "\n");
    result = {summary.status, summary.timesteps, summary.wall_seconds, dir / "policy.ckpt", dir / "policy-best.ckpt",
              report};
  });
  return result;
}

std::vector<TeamSetting> parse_mix(const std::string& list) {
  std::vector<TeamSetting> out;
  if (list.empty()) return out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    const std::optional<std::vector<std::uint64_t>> pair = split_numbers(item, ':');
    if (!pair || pair->size() != 2) {
      throw UsageError("--mix: expected SIZE:ROBOTS,... (e.g. 13:2,16:3), got the entry '" + item + "'");
    }
    const std::uint64_t size = (*pair)[0], robots = (*pair)[1];
    if (size < 11 || size > 64) throw UsageError("--mix: SIZE must be in 11..64, got " + std::to_string(size) + " in '" + item + "'");
    if (robots < 1 || robots > 64) {
      throw UsageError("--mix: ROBOTS must be in 1..64, got " + std::to_string(robots) + " in '" + item + "'");
    }
    out.push_back({static_cast<int>(size), static_cast<std::size_t>(robots)});
  }
  if (list.back() == ',') throw UsageError("--mix: empty entry at the end");
  return out;
}

namespace {

// A --mix run's own setting (--size and --agents: the validation maps of its evaluations and
// the policy's agent count) is the mix's largest team (of those, the largest map); flags
// given must agree.
void adopt_mix_setting(TrainOptions& o, const CLI::App& command) {
  const std::vector<TeamSetting> mix = parse_mix(o.mix);
  const TeamSetting largest = *std::max_element(mix.begin(), mix.end(), [](const TeamSetting& a, const TeamSetting& b) {
    return a.robots != b.robots ? a.robots < b.robots : a.size < b.size;
  });
  const std::string setting = std::to_string(largest.size) + ":" + std::to_string(largest.robots);
  if ((command.count("--size") > 0 && o.size != largest.size) ||
      (command.count("--agents") > 0 && o.agents != largest.robots)) {
    throw UsageError("--mix: the run's own setting is the largest team, " + setting +
                     " (leave --size and --agents out or give those)");
  }
  o.size = largest.size;
  o.agents = largest.robots;
}

}  // namespace

void add_checkpoint_flag(CLI::App& c, TrainOptions& o) {
  c.add_option("--checkpoint-interval", o.checkpoint_interval,
               "Write a checkpoint every this many iterations (0: at the end only). A value learner's checkpoint "
               "holds its replay buffer, hundreds of MB on Smorphi maps")
      ->capture_default_str()
      ->check(whole_number(false));
}

void add_imitation_flags(CLI::App& c, TrainOptions& o) {
  c.add_option("--imitate", o.imitate,
               "DAgger rounds from the teacher (--teacher) before PPO; 0: none")
      ->capture_default_str()
      ->check(whole_number(false));
  c.add_option("--teacher", o.teacher,
               "Who labels the DAgger rounds: greedy (the greedy planner, which sees the whole world) or plans (each "
               "robot's next-step plan that gives way, on what the team knows; the greedy planner where it has none)")
      ->capture_default_str()
      ->check(CLI::IsMember({"greedy", "plans"}));
  c.add_option("--imitate-episodes", o.imitate_episodes, "Episodes per DAgger round")
      ->capture_default_str()
      ->check(whole_number(true));
  c.add_option("--imitate-epochs", o.imitate_epochs, "Behaviour-cloning epochs after each DAgger round")
      ->capture_default_str()
      ->check(whole_number(true));
  c.add_option("--imitate-replay", o.imitate_replay,
               "Each behaviour-cloning epoch passes over R rounds' worth of samples drawn from all rounds "
               "(a round then costs the same however many came before); 0: every sample")
      ->capture_default_str()
      ->check(whole_number(false));
  c.add_option("--imitate-reconfigure-weight", o.imitate_reconfigure_weight,
               "Weight of the samples the teacher labels with a reconfiguration in each behaviour-cloning fit (the "
               "moves weigh 1)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* c = app.add_subcommand("train", "Train a team with MAPPO, IPPO, VDN or QMIX on the training maps of a size");
  auto* map = c->add_option("--map", o->map, "Train on this map only");
  c->add_option("--size", o->size, "Train on the shipped training maps of this size")
      ->check(CLI::IsMember({13, 16, 18, 20}))
      ->capture_default_str()
      ->excludes(map);
  c->add_flag("--generated", o->generated,
              "Train on a fresh generated map of --size every episode (seeded from the run's seed) instead of the "
              "training maps")
      ->excludes(map);
  c->add_option("--maps-dir", o->maps_dir, "Folder of the shipped maps (train/, test/, validation/, compare/)")
      ->capture_default_str();
  c->add_option("--agents", o->agents, "Number of robots")->capture_default_str()->check(CLI::Range(1, 64));
  c->add_option("--algo", o->algo, "mappo, ippo, vdn or qmix")
      ->check(CLI::IsMember(decpomdp::algorithm_name_list()))
      ->capture_default_str();
  c->add_option("--preset", o->preset, "Hyperparameters: coverage, default or paper_table2")->capture_default_str();
  c->add_option("--set", o->set, "Override a hyperparameter, FIELD=VALUE (repeatable)");
  c->add_option("--steps", o->steps, "Training budget in joint steps")->capture_default_str()->check(whole_number(false));
  c->add_option("--time-limit", o->time_limit,
                "Stop at the first ten-iteration boundary after this many seconds (0: none; --steps still caps)")
      ->capture_default_str();
  c->add_option("--threads", o->threads, "Worker threads (results do not depend on them)")
      ->capture_default_str()
      ->check(whole_number(true));
  c->add_option("--seed", o->seed, "Run seed")->capture_default_str()->check(whole_number(false));
  add_world_flags(*c, *o);
  c->add_option("--eval-interval", o->eval_interval, "Evaluate every this many iterations")
      ->capture_default_str()
      ->check(whole_number(false));
  c->add_option("--eval-episodes", o->eval_episodes, "Evaluation episodes per validation map")
      ->capture_default_str()
      ->check(whole_number(false));
  add_imitation_flags(*c, *o);
  add_checkpoint_flag(*c, *o);
  c->add_option(
      "--mix", o->mix,
      "Train over generated maps of several settings, SIZE:ROBOTS,... (e.g. 13:2,16:3,18:4,20:5): one "
      "policy for every team (needs --generated, and --neighbours where the teams differ; DAgger rounds mix the settings, PPO "
      "iterations (ippo) take them in turn; the run's own setting, for its evaluations, is the largest team)");
  c->add_option("--mix-schedule", o->mix_schedule,
                "How DAgger rounds use the --mix settings: interleaved (every round mixes them) or stages (each in "
                "turn, in the order given, an equal share of the rounds: a curriculum, smallest first)")
      ->capture_default_str()
      ->check(CLI::IsMember({"interleaved", "stages"}));
  c->add_option("--start-from", o->start_from,
                "Start PPO from this policy file's actors (trained in the same world; PPO trains the file's network "
                "as it is)")
      ->excludes("--imitate");
  c->add_option("--out", o->out, "Run folder")->required();
  c->add_option("--resume", o->resume, "Continue the run of this folder (or checkpoint) with the same settings");
  c->add_flag("--overwrite", o->overwrite, "Start afresh in an output folder that already holds a run (its checkpoints are deleted)");
  c->add_flag("--quiet", o->quiet, "No progress lines");
  c->callback([o, c] {
    if (!o->mix.empty()) adopt_mix_setting(*o, *c);
    decpomdp::distributed::Group& processes = program::Processes::group();  // mpirun -np K: data-parallel
    const TrainResult result = train_team(*o, processes);
    if (processes.rank() == 0) std::fputs(result.report.c_str(), stdout);
    if (result.status == "interrupted") exit_status() = 130;
  });
}

}  // namespace smorphi_cli
