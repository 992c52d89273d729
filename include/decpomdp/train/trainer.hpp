/// @file trainer.hpp
/// @brief The training loop around any Algorithm (MAPPO, IPPO or one of your own, see
/// algorithm.hpp): rollouts on a thread pool, periodic
/// deterministic evaluation, `progress.csv` / `timing.csv` / `summary.json`, a progress
/// display, Ctrl-C handling and atomic, versioned, checksummed checkpoints with exact resume.
///
/// Output folder of a run:
/// | file | content |
/// |---|---|
/// | `config.json` | algorithm, hyperparameters, options, spaces, metric names |
/// | `progress.csv` | one row per iteration: the episodes that ended, the algorithm's update statistics (one column per field of its `update_type`), the evaluations; only deterministic columns, so the same seed gives the same file byte for byte (any thread count) |
/// | `timing.csv` | wall-clock columns per iteration (elapsed, collect, update, evaluation seconds, steps per second) |
/// | `summary.json` | status, totals, the latest and the best evaluation |
/// | `checkpoints/iteration-<8 digits>.ckpt` | full state for an exact resume (the newest `keep_checkpoints`) |
/// | `policy.ckpt` | the actors only, for deployment (train::Policy::load) |
/// | `policy-best.ckpt` | the actors after the best evaluation so far (Trainer::rank_evaluations_by) |
///
/// Every file but the two logs is written atomically; the logs are appended a flushed row
/// at a time and trimmed back to the checkpoint on resume, so a run killed at any moment
/// and resumed writes the same files as an uninterrupted one (`timing.csv` and the wall
/// times aside).
///
/// Spread over processes (spread_over(), for example the ranks of `mpirun`), every process
/// runs the same Trainer: each steps its block of the training environments and computes
/// its share of the learner's work, rank 0 alone writes the files, and the run is the same
/// byte for byte as in one process with the same seed and `num_envs`.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/algorithm.hpp"
#include "decpomdp/concepts.hpp"
#include "decpomdp/distributed/group.hpp"
#include "decpomdp/episodes.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/ppo/stats.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/reflect.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/train/checkpoint.hpp"
#include "decpomdp/train/evaluate.hpp"
#include "decpomdp/train/interrupt.hpp"
#include "decpomdp/train/log.hpp"
#include "decpomdp/train/options.hpp"
#include "decpomdp/train/policy.hpp"
#include "decpomdp/train/progress.hpp"
#include "decpomdp/vector_env.hpp"
#include "decpomdp/version.hpp"

namespace decpomdp::train {

/// @brief How a run() ended and what it left behind.
struct Summary {
  std::string status;                     ///< "completed" (budget reached) or "interrupted"
  std::uint64_t iterations = 0;           ///< iterations completed in all
  std::uint64_t timesteps = 0;            ///< joint environment steps collected in all
  std::uint64_t episodes = 0;             ///< training episodes finished in all
  double wall_seconds = 0.0;              ///< training time, resumed sessions included
  std::optional<EvaluationResult> evaluation;  ///< the latest evaluation
  std::uint64_t evaluation_iteration = 0; ///< the iteration it followed
  std::optional<EvaluationResult> best;   ///< the best evaluation (Trainer::rank_evaluations_by)
  std::uint64_t best_iteration = 0;       ///< the iteration it followed
  std::filesystem::path checkpoint;       ///< the last checkpoint written (empty if none)
  std::filesystem::path policy;           ///< the policy file written (empty if none)
};

/// @brief What a Trainer reports while it runs.
/// @tparam Report The algorithm's IterationReportOf.
template <class Report>
struct TrainerCallbacksOf {
  /// @brief After every iteration (and its evaluation, if one ran: else null).
  std::function<void(const Report&, const EvaluationResult*)> on_iteration;
};

/// @brief The callbacks of a Trainer of MAPPO or IPPO.
using TrainerCallbacks = TrainerCallbacksOf<IterationReportOf<ppo::UpdateStats>>;

/// @brief Ranks evaluations for `policy-best.ckpt`: whether @p candidate beats @p best.
using EvaluationOrder = std::function<bool(const EvaluationResult& candidate, const EvaluationResult& best)>;

/// @brief The default EvaluationOrder: the higher greedy mean return.
/// @param candidate A new evaluation.
/// @param best The best so far.
/// @return Whether the candidate's greedy mean return is higher.
[[nodiscard]] inline bool higher_greedy_return(const EvaluationResult& candidate, const EvaluationResult& best) {
  return candidate.greedy.mean_return > best.greedy.mean_return;
}

/// @brief Where two JSON values first differ, for errors that refuse a changed setting.
/// @param before The value recorded.
/// @param now The value given now.
/// @return Empty if equal, else "PATH: BEFORE before, NOW now" (PATH a JSON pointer).
[[nodiscard]] inline std::string first_difference(const nlohmann::json& before, const nlohmann::json& now) {
  const nlohmann::json patch = nlohmann::json::diff(before, now);
  if (patch.empty()) return {};
  const nlohmann::json::json_pointer at(patch.front().at("path").get<std::string>());
  auto value = [&](const nlohmann::json& j) { return j.contains(at) ? j.at(at).dump() : std::string("absent"); };
  return (at.empty() ? std::string("the value") : at.to_string()) + ": " + value(before) + " before, " + value(now) +
         " now";
}

/// @brief @p distinct environments repeated in turn until there are @p count (for example
/// one Smorphi world per training map, spread over `num_envs` workers).
/// @tparam Env A copyable environment type.
/// @param distinct At least one environment.
/// @param count How many are wanted.
/// @return `count` environments: distinct[0], distinct[1], ..., distinct[0], ...
/// @throws std::invalid_argument if @p distinct is empty.
template <class Env>
[[nodiscard]] std::vector<Env> replicate(const std::vector<Env>& distinct, std::size_t count) {
  if (distinct.empty()) throw std::invalid_argument("replicate: needs at least one environment");
  std::vector<Env> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(distinct[i % distinct.size()]);
  return out;
}

/// @brief Trains an Algorithm (MAPPO, IPPO or a user's own) on a list of training
/// environments and evaluates it on separate ones.
///
/// @code
/// using decpomdp::train::Trainer;
/// Trainer<MyEnv, decpomdp::MAPPO> trainer(train_envs, eval_envs, config, options);
/// if (resume) trainer.resume(options.output_dir);      // newest checkpoint of the run
/// decpomdp::train::Summary s = trainer.run(decpomdp::Budget{5'000'000});
/// @endcode
/// @tparam Env The environment type (an Environment; MaskedEnvironment and ReportsMetrics
/// are used when modelled).
/// @tparam Learner An Algorithm on Env (algorithm.hpp): MAPPO, IPPO or one of your own.
template <Environment Env, class Learner>
class Trainer {
  static_assert(explain_algorithm<Learner, Env>());

 public:
  using env_type = Env;          ///< the environment type
  using learner_type = Learner;  ///< the learner type
  using config_type = typename Learner::config_type;  ///< the learner's hyperparameters
  using report_type = IterationReportOf<typename Learner::update_type>;  ///< what an iteration reports
  using callbacks_type = TrainerCallbacksOf<report_type>;  ///< what run() reports to

  /// @brief Sets up a run; nothing is written until run().
  /// @param train_envs Exactly `config.num_envs` environments with equal sizes (their
  /// contents may differ, e.g. one map each; see replicate()).
  /// @param eval_envs Evaluation environments with the same sizes (may be empty).
  /// @param config The hyperparameters (`config.num_envs` environments).
  /// @param options Seed, threads, output folder, evaluation and checkpoint settings.
  /// @throws std::invalid_argument for a bad config, a wrong number of environments or
  /// environments of different sizes.
  Trainer(std::vector<Env> train_envs, std::vector<Env> eval_envs, config_type config, Options options)
      : config_(std::move(config)),
        options_(std::move(options)),
        pool_(std::make_unique<ThreadPool>(options_.threads)),
        learner_(make_learner(train_envs, config_, options_)),
        envs_(std::move(train_envs), SeedTree{options_.seed}.stream(Stream::environments), *pool_,
              vector_env_options_for<Learner>(true)),
        evaluator_(std::move(eval_envs), options_.eval_seed, options_.eval_episodes, options_.eval_max_steps) {
    if (evaluator_.size() > 0 && !(ppo::spaces_of(evaluator_.env(0)) == learner_.actors().spaces())) {
      throw std::invalid_argument("Trainer: the evaluation environments have spaces " +
                                  to_json(ppo::spaces_of(evaluator_.env(0))).dump() +
                                  ", the training environments " + to_json(learner_.actors().spaces()).dump());
    }
  }

  /// @brief The hyperparameters.
  /// @return The config.
  [[nodiscard]] const config_type& config() const noexcept { return config_; }
  /// @brief The run options.
  /// @return The options.
  [[nodiscard]] const Options& options() const noexcept { return options_; }
  /// @brief The learner (its actors are the policy).
  /// @return A const reference.
  [[nodiscard]] const Learner& learner() const noexcept { return learner_; }
  /// @brief The output folder.
  /// @return `options().output_dir`.
  [[nodiscard]] std::filesystem::path output_dir() const { return options_.output_dir; }
  /// @brief The current policy.
  /// @return A copy of the learner's actors as a Policy, with the environment description.
  [[nodiscard]] Policy policy() const {
    Policy p(learner_.actors());
    p.set_environment(environment_);
    return p;
  }
  /// @brief Describes the environments, for every policy file the trainer writes (see
  /// Policy::environment()).
  /// @param description Any JSON value.
  void describe_environment(nlohmann::json description) { environment_ = std::move(description); }
  /// @brief Adds a section to `config.json` (what a program built on the trainer records of
  /// its run, such as the world it trains in). It is written with the trainer's own fields
  /// whenever `config.json` is, so the file holds it from the start of the run.
  /// @param name The section's key (not one of the trainer's own).
  /// @param section Any JSON value.
  /// @throws std::invalid_argument for one of the trainer's keys.
  void describe_run(const std::string& name, nlohmann::json section) {
    if (config_json().contains(name) || name == "teams")
      throw std::invalid_argument("Trainer::describe_run: '" + name + "' is the trainer's own");
    run_sections_[name] = std::move(section);
  }
  /// @brief Sets a function that adds fields to `summary.json` before it is written (one
  /// atomic write, so the file never lacks them).
  /// @param add Called with the summary and its JSON, which it may extend.
  void summarise_with(std::function<void(const Summary&, nlohmann::json&)> add) { summarise_with_ = std::move(add); }
  /// @brief Sets how evaluations are ranked: each one that beats the best so far becomes
  /// the best, and `policy-best.ckpt` is written from it. Default: higher_greedy_return.
  /// @param order The ranking; the best so far is part of every checkpoint, so a resumed
  /// run keeps it.
  void rank_evaluations_by(EvaluationOrder order) { best_order_ = std::move(order); }
  /// @brief Spreads the run over processes: each one runs this Trainer with the same
  /// arguments and calls this first; rank 0 writes the output folder, the others write
  /// nothing. Evaluations run on every process alike (their results decide what rank 0
  /// writes), and a Ctrl-C or SIGTERM ends the run after the iteration in progress, when
  /// every process agrees.
  /// @param group The processes; must outlive the Trainer.
  /// @throws std::logic_error after run() or resume().
  void spread_over(distributed::Group& group)
    requires SpreadsOver<Learner>
  {
    if (started_) throw std::logic_error("Trainer::spread_over: the run has already started");
    group_ = &group;
    learner_.spread_over(group);
    envs_.spread_over(group);
    for (VectorEnv<Env>& team : teams_) team.spread_over(group);
  }

  /// @brief Trains teams of other sizes too, with one learner: iteration i (counting from 0)
  /// runs on the training environments given to the constructor when i is a multiple of
  /// `teams.size() + 1`, else on `teams[i mod (teams.size() + 1) - 1]`. Each team's
  /// environments keep their episodes between its iterations and are checkpointed; the
  /// evaluations stay on the evaluation environments given to the constructor. Call it once,
  /// before resume() or run().
  /// @param teams For each team, exactly `config.num_envs` environments of equal spaces; the
  /// learner decides which teams it can take (PPO: actors that serve any team, a critic whose
  /// input does not grow with the team).
  /// @throws std::logic_error after run() or resume() or a second call;
  /// std::invalid_argument for a team the learner cannot take or of the wrong size.
  void rotate_over(std::vector<std::vector<Env>> teams) requires TrainsTeams<Learner, Env> {
    if (started_ || !teams_.empty())
      throw std::logic_error("Trainer::rotate_over: call it once, before the run starts");
    for (std::size_t k = 0; k < teams.size(); ++k) {
      learner_.add_team(training_spaces(teams[k], config_, " for team " + std::to_string(k + 1)));
      teams_.emplace_back(std::move(teams[k]),
                          SeedTree{options_.seed}.stream(Stream::environments).child("team").child(k + 1), *pool_,
                          vector_env_options_for<Learner>(true));
      teams_.back().spread_over(*group_);
    }
  }

  /// @brief Makes the output folder ready for a fresh run: refuses one that holds a run
  /// (unless `overwrite`) and removes the old run's files. run() does this itself; call it
  /// first when work before run() writes into the folder. Does nothing without an output
  /// folder, after resume() or a second time.
  /// @throws std::runtime_error if the folder holds a run and `overwrite` is not set.
  void prepare_output() {
    if (!writes() || started_ || output_prepared_) return;
    const std::filesystem::path dir = out();
    std::filesystem::create_directories(dir);
    const bool holds_run = std::filesystem::exists(dir / "progress.csv") || !list_checkpoints(dir).empty();
    if (holds_run && !options_.overwrite) {
      throw std::runtime_error(dir.string() + " already holds a training run; resume it or set overwrite");
    }
    io::remove_temporary_files(dir);
    io::remove_temporary_files(dir / "checkpoints");
    for (const char* name : {"progress.csv", "timing.csv", "summary.json", "config.json", "policy.ckpt", "policy-best.ckpt"}) {
      std::error_code ec;
      std::filesystem::remove(dir / name, ec);
    }
    for (const auto& [iteration, path] : list_checkpoints(dir)) {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
    output_prepared_ = true;  // only once the folder passed the check
  }

  /// @brief Starts training from these actors instead of freshly initialised ones (for
  /// example a policy learned by imitation). Checkpoints hold them from the first on, so a
  /// resumed run needs no second call.
  /// @param actors Actors of the learner's spaces and network shapes.
  /// @throws std::logic_error after run() or resume(); std::invalid_argument if they do not fit.
  void start_from(const ppo::Actors& actors)
    requires StartsFromActors<Learner>
  {
    if (started_) throw std::logic_error("Trainer::start_from: the run has already started");
    learner_.set_actors(actors);
  }

  /// @brief Continues a run from a checkpoint: restores the learner, the environments'
  /// positions and the counters, and trims `progress.csv` / `timing.csv` of the output
  /// folder back to the checkpoint's iteration (copying them from the checkpoint's run
  /// folder when that is another one). run() then continues exactly as the interrupted run
  /// would have, bit for bit.
  /// @param from A checkpoint file, or a run folder (its newest checkpoint is used).
  /// @throws std::runtime_error if there is no checkpoint, or it is damaged, or it was
  /// written for other environments, hyperparameters, seed or algorithm.
  void resume(const std::filesystem::path& from) {
    std::filesystem::path file = from;
    std::optional<nn::Archive> archive;
    together([&] {
      if (std::filesystem::is_directory(from)) {
        const auto latest = latest_checkpoint(from);
        if (!latest) throw std::runtime_error(from.string() + ": no checkpoints in " + (from / "checkpoints").string());
        file = *latest;
      }
      archive = nn::Archive::read(file);
    });
    restore(*archive);
    resumed_from_ = file;
    started_ = true;
    if (!writes()) return;
    std::filesystem::create_directories(out());
    io::remove_temporary_files(out());
    io::remove_temporary_files(out() / "checkpoints");
    const std::filesystem::path source_run = run_folder_of(file);
    for (const char* name : {"progress.csv", "timing.csv"}) {
      if (!keep_rows_until(source_run / name, out() / name, learner_.iterations())) {
        std::error_code ec;
        std::filesystem::remove(out() / name, ec);
      }
    }
    write_config();
  }

  /// @brief Trains until @p budget timesteps have been collected in all (resumed parts
  /// included) or Ctrl-C / SIGTERM arrives. On a signal the iteration in progress is
  /// dropped and the state after the last completed iteration is checkpointed, so a
  /// resume continues seamlessly; a second signal ends the process at once.
  /// @param budget Total joint environment steps.
  /// @param callbacks Optional per-iteration callback.
  /// @return How it ended (also written to `summary.json`).
  /// @throws std::runtime_error if the output folder already holds a run (and neither
  /// resume() nor `overwrite` was used), or on an I/O error.
  Summary run(Budget budget, const callbacks_type& callbacks = {}) {
    InterruptGuard guard;
    const auto session_start = std::chrono::steady_clock::now();
    const double elapsed_before = elapsed_seconds_;
    if (!started_) {
      together([this] { prepare_output(); });
      envs_.reset();
      for (VectorEnv<Env>& team : teams_) team.reset();
      started_ = true;
    }
    if (metric_names_.empty()) read_metric_names();
    if (writes()) {
      if (!config_written_) write_config();
      open_logs();
    }
    Progress progress(group_->rank() == 0 ? options_.progress : ProgressMode::none);  // one display per run
    if (resumed_from_) {
      progress.message("resumed from " + resumed_from_->string() + " at iteration " +
                       std::to_string(learner_.iterations()));
      resumed_from_.reset();
    }
    nn::Archive boundary = snapshot_state();
    std::uint64_t checkpointed_iteration = last_checkpoint_iteration_;
    std::string status = "completed";
    // A state too large to copy every iteration (a value learner's replay buffer) is not:
    // the learner then runs every iteration to its end, and the state is taken when a
    // checkpoint needs it. A smaller one is copied at each iteration's end, so that an
    // interrupt can stop the learner within an iteration and drop the half-done part.
    bool copy_each_iteration = boundary.content_size() <= options_.copied_state_limit;
    // Spread, the processes stop together at an iteration's end (a poll inside one would
    // need every process to see the signal at the same step).
    const std::function<bool()> stop_within = [spread = group_->spread(), &copy_each_iteration] {
      return !spread && copy_each_iteration && InterruptGuard::interrupted();
    };
    while (learner_.timesteps() < budget.timesteps) {
      if (group_->any(InterruptGuard::interrupted())) {
        status = "interrupted";
        break;
      }
      const auto iteration_start = std::chrono::steady_clock::now();
      const std::uint64_t timesteps_before = learner_.timesteps();
      const std::optional<report_type> report = iterate(stop_within);
      if (!report) {
        restore(boundary);  // drop the half-done iteration
        status = "interrupted";
        break;
      }
      std::optional<EvaluationResult> evaluation;
      double eval_seconds = 0.0;
      if (options_.eval_interval > 0 && report->iteration % options_.eval_interval == 0 && evaluator_.size() > 0) {
        const auto eval_start = std::chrono::steady_clock::now();
        evaluation = evaluate();
        eval_seconds = seconds_since(eval_start);
        note_evaluation(*evaluation, report->iteration);
      }
      const double iteration_seconds = seconds_since(iteration_start);
      const double steps_per_second = static_cast<double>(report->timesteps - timesteps_before) / iteration_seconds;
      elapsed_seconds_ = elapsed_before + seconds_since(session_start);
      last_iteration_ = reflect::to_json(report->update);
      last_iteration_["training"] = stats_json(report->training);
      if (writes()) {
        progress_log_.write(progress_row(*report, evaluation ? &*evaluation : nullptr));
        timing_log_.write({format_number(report->iteration), format_number(report->timesteps),
                           format_number(elapsed_seconds_), format_number(report->collect_seconds),
                           format_number(report->update_seconds), format_number(eval_seconds),
                           format_number(steps_per_second)});
      }
      const bool checkpoint_due =
          writes() && options_.checkpoint_interval > 0 && report->iteration % options_.checkpoint_interval == 0;
      if (copy_each_iteration || checkpoint_due) {
        boundary = snapshot_state();
        copy_each_iteration = copy_each_iteration && boundary.content_size() <= options_.copied_state_limit;
      }
      if (checkpoint_due) {
        write_checkpoint(boundary);
        checkpointed_iteration = report->iteration;
      }
      ProgressLine line;
      line.iteration = report->iteration;
      line.timesteps = report->timesteps;
      line.budget = budget.timesteps;
      line.has_return = report->training.episodes > 0;
      line.mean_return = report->training.mean_return;
      line.has_eval = evaluation.has_value();
      line.eval_return = evaluation ? evaluation->greedy.mean_return : 0.0;
      line.steps_per_second = steps_per_second;
      progress.update(line);
      if (callbacks.on_iteration) callbacks.on_iteration(*report, evaluation ? &*evaluation : nullptr);
    }
    if (status == "completed" && evaluator_.size() > 0 && (!last_eval_ || last_eval_iteration_ != learner_.iterations())) {
      note_evaluation(evaluate(), learner_.iterations());
    }
    elapsed_seconds_ = elapsed_before + seconds_since(session_start);
    Summary summary = make_summary(status);
    if (writes()) {
      if (checkpointed_iteration != learner_.iterations() || last_checkpoint_.empty()) {
        boundary = snapshot_state();
        write_checkpoint(boundary);
      }
      summary.checkpoint = last_checkpoint_;
      summary.policy = out() / "policy.ckpt";
      policy().save(summary.policy);
      nlohmann::json summary_file = summary_json(summary);
      if (summarise_with_) summarise_with_(summary, summary_file);
      io::write_text_atomically(out() / "summary.json", summary_file.dump(2) + "\n");
    }
    if (status == "interrupted") {
      progress.message(summary.checkpoint.empty()
                           ? std::string("interrupted at iteration ") + std::to_string(learner_.iterations())
                           : "interrupted: saved " + summary.checkpoint.string() + "; resume from " +
                                 out().string() + " to continue");
    }
    progress.finish();
    return summary;
  }

  /// @brief Evaluates the current policy on the evaluation environments (greedy and
  /// sampled, fixed seeds).
  /// @return Both results (no episodes if there are no evaluation environments).
  EvaluationResult evaluate() { return evaluator_.evaluate(learner_.actors(), *pool_); }

  /// @brief Evaluates the current policy and records the result as the evaluation of the
  /// current iteration, a candidate for the best one (for example the policy given to
  /// start_from(), before run()); prepares the output folder first.
  /// @return The evaluation.
  EvaluationResult record_evaluation() {
    prepare_output();
    EvaluationResult e = evaluate();
    note_evaluation(e, learner_.iterations());
    return e;
  }

  /// @brief Writes the full state (a checkpoint) to a file of your choice.
  /// @param file The file (written atomically).
  void save_checkpoint(const std::filesystem::path& file) { snapshot_state().write(file); }

 private:
  // The spaces of one team's training environments: exactly config.num_envs, of equal spaces.
  static ppo::Spaces training_spaces(const std::vector<Env>& envs, const config_type& config, const std::string& team) {
    if (envs.size() != config.num_envs) {
      throw std::invalid_argument("Trainer: config.num_envs is " + std::to_string(config.num_envs) + " but " +
                                  std::to_string(envs.size()) + " training environments were given" + team +
                                  " (train::replicate repeats a list)");
    }
    const ppo::Spaces spaces = ppo::spaces_of(envs.front());
    for (std::size_t i = 1; i < envs.size(); ++i) {
      if (!(ppo::spaces_of(envs[i]) == spaces)) {
        throw std::invalid_argument("Trainer: training environment " + std::to_string(i) + team +
                                    " has other sizes than environment 0");
      }
    }
    return spaces;
  }
  static Learner make_learner(const std::vector<Env>& envs, const config_type& config, const Options& options) {
    return Learner(training_spaces(envs, config, ""), config, options.seed, options.threads);
  }

  // Runs @p work on every process; if it fails on any, it fails on all (distributed::together).
  template <class Work>
  void together(Work&& work) {
    distributed::together(*group_, work, "Trainer: another process of the run failed (see its message)");
  }

  [[nodiscard]] bool writes() const { return !options_.output_dir.empty() && group_->rank() == 0; }
  [[nodiscard]] std::filesystem::path out() const { return options_.output_dir; }
  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  void read_metric_names() {
    if constexpr (ReportsMetrics<Env>) {
      for (const Metric& m : envs_.env(0).metrics()) {
        if (metric_names_.size() == EpisodeRecord::max_metrics) break;
        metric_names_.emplace_back(m.name);
      }
    }
  }

  nlohmann::json config_json() const {
    return {{"algorithm", std::string(Learner::name())},
            {"library_version", std::string(version_string)},
            {"config", reflect::to_json(config_)},
            {"options", reflect::to_json(options_)},
            {"spaces", to_json(learner_.actors().spaces())},
            {"metrics", metric_names_},
            {"train_envs", envs_.num_envs()},
            {"eval_envs", evaluator_.size()}};
  }

  // config.json: the trainer's own fields, and the teams of rotate_over() when there are any.
  nlohmann::json run_json() const {
    nlohmann::json j = config_json();
    if (!teams_.empty()) {
      j["teams"] = nlohmann::json::array();
      for (const VectorEnv<Env>& team : teams_) j["teams"].push_back(to_json(ppo::spaces_of(team.env(0))));
    }
    return j;
  }

  void write_config() {
    if (metric_names_.empty()) read_metric_names();
    nlohmann::json j = run_json();
    j.update(run_sections_);
    const std::string text = j.dump(2) + "\n";
    std::filesystem::create_directories(out());
    io::write_text_atomically(out() / "config.json", text);
    config_written_ = true;
  }

  std::vector<std::string> progress_header() const {
    std::vector<std::string> h{"iteration",   "timesteps",   "episodes",   "iteration_episodes",
                               "mean_return", "min_return",  "max_return", "mean_length"};
    for (const auto& m : metric_names_) h.push_back("mean_" + m);
    for (const reflect::Help& column : Learner::update_type::help) h.emplace_back(column.field);
    if (evaluator_.size() > 0) {
      for (const char* mode : {"greedy", "sampled"}) {
        const std::string p = std::string("eval_") + mode + "_";
        h.push_back(p + "mean_return");
        h.push_back(p + "mean_length");
        for (const auto& m : metric_names_) h.push_back(p + "mean_" + m);
      }
    }
    if (!teams_.empty()) h.emplace_back("team");  // rotate_over(): which team the iteration trained
    return h;
  }

  void open_logs() {
    if (progress_log_.is_open()) return;
    const bool append = learner_.iterations() > 0;
    progress_log_ = CsvLog(out() / "progress.csv", progress_header(), append);
    timing_log_ = CsvLog(out() / "timing.csv",
                         {"iteration", "timesteps", "elapsed_seconds", "collect_seconds", "update_seconds",
                          "eval_seconds", "steps_per_second"},
                         append);
  }

  // The metric cells of some episodes, matched by name (empty where absent).
  void metric_cells(const EpisodeStats& s, std::vector<std::string>& row) const {
    for (const auto& name : metric_names_) {
      std::string cell;
      for (std::size_t m = 0; m < s.metric_count; ++m) {
        if (s.metrics[m].name == name && s.episodes > 0) cell = format_number(s.metrics[m].value);
      }
      row.push_back(cell);
    }
  }

  std::vector<std::string> progress_row(const report_type& r, const EvaluationResult* eval) const {
    std::vector<std::string> row{format_number(r.iteration), format_number(r.timesteps), format_number(r.episodes),
                                 format_number(r.training.episodes)};
    const bool any = r.training.episodes > 0;
    for (double v : {r.training.mean_return, r.training.min_return, r.training.max_return, r.training.mean_length}) {
      row.push_back(any ? format_number(v) : "");
    }
    metric_cells(r.training, row);
    reflect::for_each_field(r.update, [&](std::string_view, const auto& value) { row.push_back(format_number(value)); });
    if (evaluator_.size() > 0) {
      for (const EpisodeStats* s : {eval ? &eval->greedy : nullptr, eval ? &eval->sampled : nullptr}) {
        if (s == nullptr) {
          row.insert(row.end(), 2 + metric_names_.size(), "");
          continue;
        }
        row.push_back(format_number(s->mean_return));
        row.push_back(format_number(s->mean_length));
        metric_cells(*s, row);
      }
    }
    if (!teams_.empty()) row.push_back(format_number(team_of(r.iteration - 1)));
    return row;
  }

  void note_evaluation(const EvaluationResult& e, std::uint64_t iteration) {
    last_eval_ = e;
    last_eval_iteration_ = iteration;
    if (!best_eval_ || best_order_(e, *best_eval_)) {
      best_eval_ = e;
      best_eval_iteration_ = iteration;
      if (writes()) {
        std::filesystem::create_directories(out());
        policy().save(out() / "policy-best.ckpt");
      }
    }
  }

  static nlohmann::json stats_json(const EpisodeStats& s) {
    nlohmann::json j = {{"episodes", s.episodes},     {"mean_return", s.mean_return}, {"min_return", s.min_return},
                        {"max_return", s.max_return}, {"mean_length", s.mean_length}};
    for (std::size_t m = 0; m < s.metric_count; ++m) j["mean_" + std::string(s.metrics[m].name)] = s.metrics[m].value;
    return j;
  }
  static nlohmann::json eval_json(const std::optional<EvaluationResult>& e, std::uint64_t iteration) {
    if (!e) return nullptr;
    return {{"iteration", iteration}, {"greedy", stats_json(e->greedy)}, {"sampled", stats_json(e->sampled)}};
  }

  Summary make_summary(const std::string& status) const {
    Summary s;
    s.status = status;
    s.iterations = learner_.iterations();
    s.timesteps = learner_.timesteps();
    s.episodes = learner_.episodes();
    s.wall_seconds = elapsed_seconds_;
    s.evaluation = last_eval_;
    s.evaluation_iteration = last_eval_iteration_;
    s.best = best_eval_;
    s.best_iteration = best_eval_iteration_;
    s.checkpoint = last_checkpoint_;
    return s;
  }

  nlohmann::json summary_json(const Summary& s) const {
    nlohmann::json j = {{"status", s.status},
                        {"algorithm", std::string(Learner::name())},
                        {"library_version", std::string(version_string)},
                        {"seed", options_.seed},
                        {"threads", pool_->size()},
                        {"processes", group_->size()},
                        {"iterations", s.iterations},
                        {"timesteps", s.timesteps},
                        {"episodes", s.episodes},
                        {"wall_seconds", s.wall_seconds},
                        {"evaluation", eval_json(s.evaluation, s.evaluation_iteration)},
                        {"best_evaluation", eval_json(s.best, s.best_iteration)},
                        {"checkpoint", s.checkpoint.string()},
                        {"policy", s.policy.string()}};
    if (!last_iteration_.is_null()) j["last_iteration"] = last_iteration_;
    return j;
  }

  // The state after the last completed iteration, as a checkpoint archive.
  nn::Archive snapshot_state() const {
    nn::Archive a("checkpoint");
    learner_.write_state(a);
    save(a, envs_.snapshot());
    for (std::size_t k = 0; k < teams_.size(); ++k) save(a, teams_[k].snapshot(), team_prefix(k + 1));
    a.put<std::uint64_t>("env/fingerprint", std::vector<std::uint64_t>{env_fingerprint()});
    const nlohmann::json meta = {{"format", "decpomdp-checkpoint"},
                                 {"num_envs", envs_.num_envs()},
                                 {"iteration", learner_.iterations()},
                                 {"elapsed_seconds", elapsed_seconds_},
                                 {"last_evaluation", eval_json(last_eval_, last_eval_iteration_)},
                                 {"best_evaluation", eval_json(best_eval_, best_eval_iteration_)},
                                 {"last_iteration", last_iteration_},
                                 {"options", output_options()},
                                 {"environment", environment_}};
    a.put_text("trainer/meta", meta.dump());
    return a;
  }

  // The options that change what a run writes (not threads, the folder, the display or when
  // an interrupt may stop an iteration): a resume must use the same.
  [[nodiscard]] nlohmann::json output_options() const {
    nlohmann::json j = reflect::to_json(options_);
    for (const char* free : {"seed", "threads", "output_dir", "progress", "overwrite", "copied_state_limit"}) {
      j.erase(free);  // the learner checks the seed
    }
    return j;
  }

  [[nodiscard]] std::uint64_t env_fingerprint() const {
    std::uint64_t h = fingerprint({envs_.observations(), envs_.states()});
    for (const VectorEnv<Env>& team : teams_) h = mix64(h ^ fingerprint({team.observations(), team.states()}));
    return h;
  }

  // Where team k's environment sections are in a checkpoint (team 0's: "env/").
  static std::string team_prefix(std::size_t k) { return "team/" + std::to_string(k) + "/env/"; }

  // rotate_over(): the team that iteration i (counting from 0) trains, 0 the constructor's.
  std::size_t team_of(std::uint64_t i) const { return static_cast<std::size_t>(i % (teams_.size() + 1)); }

  // One iteration on the team whose turn it is (rotate_over()).
  std::optional<report_type> iterate(const std::function<bool()>& stop) {
    if constexpr (TrainsTeams<Learner, Env>) {
      const std::size_t team = team_of(learner_.iterations());
      if (team > 0) return learner_.iterate(teams_[team - 1], *pool_, stop, team);
    }
    return learner_.iterate(envs_, *pool_, stop);
  }

  void restore(const nn::Archive& archive) {
    nlohmann::json meta;
    VectorEnvSnapshot snap;
    std::vector<VectorEnvSnapshot> team_snaps;
    together([&] {
      snap = read_learner(archive, meta);
      for (std::size_t k = 0; k < teams_.size(); ++k) team_snaps.push_back(load_snapshot(archive, team_prefix(k + 1)));
    });
    try {
      envs_.restore(snap);
      for (std::size_t k = 0; k < teams_.size(); ++k) teams_[k].restore(team_snaps[k]);
    } catch (const std::exception& e) {
      archive.fail(std::string("the training environments cannot be put back where they were (are they the ones "
                               "the checkpoint was written with?): ") +
                   e.what());
    }
    std::uint64_t stored = 0;
    archive.get_into<std::uint64_t>("env/fingerprint", std::span<std::uint64_t>(&stored, 1));
    if (stored != env_fingerprint()) {
      archive.fail("the restored training environments differ from the checkpoint's (other maps or settings?)");
    }
    try {
      elapsed_seconds_ = meta.at("elapsed_seconds").get<double>();
      last_iteration_ = meta.value("last_iteration", nlohmann::json());
      read_eval(meta.at("last_evaluation"), last_eval_, last_eval_iteration_);
      read_eval(meta.at("best_evaluation"), best_eval_, best_eval_iteration_);
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'trainer/meta': ") + e.what());
    }
  }

  // The checks of a checkpoint's meta against this run, and the learner's state; returns
  // the environments' snapshot.
  VectorEnvSnapshot read_learner(const nn::Archive& archive, nlohmann::json& meta) {
    try {
      meta = nlohmann::json::parse(archive.text("trainer/meta"));
      if (meta.at("format").get<std::string>() != "decpomdp-checkpoint") archive.fail("is not a training checkpoint");
      if (meta.at("num_envs").get<std::size_t>() != envs_.num_envs()) {
        archive.fail("was written with " + std::to_string(meta.at("num_envs").get<std::size_t>()) +
                     " training environments, this run has " + std::to_string(envs_.num_envs()));
      }
      // Checkpoints of earlier versions hold neither; they resume unchecked.
      const auto refuse_changed = [&](const char* key, const nlohmann::json& now, const std::string& what) {
        if (!meta.contains(key)) return;
        const std::string changed = first_difference(meta.at(key), now);
        if (!changed.empty()) archive.fail("was written " + what + " (" + changed + ")");
      };
      refuse_changed("options", output_options(), "with other training options");
      refuse_changed("environment", environment_, "for other environment settings");
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'trainer/meta': ") + e.what());
    }
    learner_.read_state(archive);
    return load_snapshot(archive);
  }

  // An evaluation as eval_json() wrote it, metrics included (named as the environment names them).
  void read_eval(const nlohmann::json& j, std::optional<EvaluationResult>& e, std::uint64_t& iteration) const {
    if (j.is_null()) {
      e.reset();
      iteration = 0;
      return;
    }
    auto stats = [&](const nlohmann::json& s) {
      EpisodeStats out;
      out.episodes = s.at("episodes").get<std::uint64_t>();
      out.mean_return = s.at("mean_return").get<double>();
      out.min_return = s.at("min_return").get<double>();
      out.max_return = s.at("max_return").get<double>();
      out.mean_length = s.at("mean_length").get<double>();
      if constexpr (ReportsMetrics<Env>) {
        for (const Metric& m : envs_.env(0).metrics()) {
          const auto value = s.find("mean_" + std::string(m.name));
          if (value == s.end() || out.metric_count == out.metrics.size()) continue;
          out.metrics[out.metric_count++] = Metric{m.name, value->get<double>()};
        }
      }
      return out;
    };
    e = EvaluationResult{stats(j.at("greedy")), stats(j.at("sampled"))};
    iteration = j.at("iteration").get<std::uint64_t>();
  }

  void write_checkpoint(const nn::Archive& state) {
    const std::filesystem::path file = checkpoint_path(out(), learner_.iterations());
    std::filesystem::create_directories(file.parent_path());
    state.write(file);
    last_checkpoint_ = file;
    last_checkpoint_iteration_ = learner_.iterations();
    prune_checkpoints(out(), options_.keep_checkpoints);
  }

  config_type config_;
  Options options_;
  std::unique_ptr<ThreadPool> pool_;
  distributed::Group* group_ = &distributed::solo();
  Learner learner_;
  VectorEnv<Env> envs_;
  std::vector<VectorEnv<Env>> teams_;  // rotate_over(): team k's environments are teams_[k - 1]
  Evaluator<Env> evaluator_;
  std::vector<std::string> metric_names_;
  nlohmann::json environment_;  // describe_environment(), saved with every policy file
  nlohmann::json run_sections_ = nlohmann::json::object();  // describe_run(), in config.json
  std::function<void(const Summary&, nlohmann::json&)> summarise_with_;
  EvaluationOrder best_order_ = higher_greedy_return;
  bool started_ = false;
  bool output_prepared_ = false;
  bool config_written_ = false;
  std::optional<std::filesystem::path> resumed_from_;
  CsvLog progress_log_;
  CsvLog timing_log_;
  double elapsed_seconds_ = 0.0;
  nlohmann::json last_iteration_;  // summary.json's "last_iteration", kept in checkpoints
  std::optional<EvaluationResult> last_eval_;
  std::uint64_t last_eval_iteration_ = 0;
  std::optional<EvaluationResult> best_eval_;
  std::uint64_t best_eval_iteration_ = 0;
  std::filesystem::path last_checkpoint_;
  std::uint64_t last_checkpoint_iteration_ = 0;
};

/// @brief Evaluates a policy on environments with fixed episode seeds, greedy or sampled
/// (what `eval --policy` programs need).
/// @tparam Env The environment type.
/// @param policy The policy.
/// @param envs The environments (each plays @p episodes episodes).
/// @param episodes Episodes per environment.
/// @param greedy Most likely actions (else sampled).
/// @param seed Root of the episode seeds (Options::eval_seed of training by default).
/// @param threads Threads (results do not depend on it).
/// @param max_steps Longest allowed episode.
/// @return The episodes' statistics.
/// @throws std::invalid_argument if the environments do not fit the policy.
template <Environment Env>
[[nodiscard]] EpisodeStats evaluate(const Policy& policy, std::vector<Env> envs, std::uint64_t episodes,
                                         bool greedy, std::uint64_t seed = 0, std::size_t threads = 1,
                                         std::uint64_t max_steps = 100000) {
  ThreadPool pool{threads};
  Evaluator<Env> evaluator(std::move(envs), seed, episodes, max_steps);
  return evaluator.run(policy.actors(), greedy, pool);
}

}  // namespace decpomdp::train
