// `dpomdp train`: see train.hpp.
//
// Two observation encodings (--memory):
// - last: each agent observes its own last observation and a one-hot of the time step (the
//   model environment's observe_time_step), so the greedy actor is a function of (step,
//   last observation). At horizons up to 2 this class holds every policy, at longer ones
//   only those that forget all but the last observation.
// - history: each agent observes a one-hot of its whole observation history (its node in
//   a complete policy tree), so every deterministic policy is learnable; the input grows
//   as |O_i|^(horizon-1).
// Reading the actor back as policy trees asks it at every node of each agent's tree.
#include "train.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <cstdio>
#include <iostream>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include <decpomdp/algorithms.hpp>
#include <decpomdp/mappo.hpp>
#include <decpomdp/train/compare.hpp>
#include <decpomdp/model.hpp>

#include "processes.hpp"

namespace dpomdp_train {
namespace {

namespace dm = decpomdp::model;

// A DecPomdpEnv whose agents observe a one-hot of their own observation history: the
// index of the history's node in the agent's complete policy tree (PolicyTree order).
class HistoryEnv {
 public:
  explicit HistoryEnv(dm::DecPomdpEnv inner) : inner_(std::move(inner)), nodes_(inner_.num_agents(), 0) {
    for (std::size_t i = 0; i < inner_.num_agents(); ++i) {
      size_ = std::max(size_, dm::PolicyTree::node_count(horizon(), inner_.model().num_observations(i)));
    }
    inner_obs_.resize(inner_.num_agents() * inner_.observation_size());
  }
  [[nodiscard]] std::size_t num_agents() const noexcept { return inner_.num_agents(); }
  [[nodiscard]] std::size_t observation_size() const noexcept { return size_; }
  [[nodiscard]] std::size_t state_size() const noexcept { return inner_.state_size(); }
  [[nodiscard]] std::size_t action_count(std::size_t agent) const { return inner_.action_count(agent); }
  [[nodiscard]] std::size_t max_action_count() const noexcept { return inner_.max_action_count(); }
  void action_mask(std::span<std::uint8_t> mask) const { inner_.action_mask(mask); }
  void reset(std::uint64_t seed, std::span<float> observations) {
    inner_.reset(seed, inner_obs_);
    std::fill(nodes_.begin(), nodes_.end(), 0);
    write(observations);
  }
  decpomdp::StepOutcome step(std::span<const int> joint_action, std::span<float> observations,
                             std::span<float> rewards) {
    const decpomdp::StepOutcome outcome = inner_.step(joint_action, inner_obs_, rewards);
    // After the last step no decision follows: the node stays put (its value is unused).
    if (inner_.time_step() < horizon()) {
      for (std::size_t i = 0; i < num_agents(); ++i) {
        nodes_[i] = nodes_[i] * inner_.model().num_observations(i) + 1 +
                    static_cast<std::size_t>(inner_.last_observations()[i]);
      }
    }
    write(observations);
    return outcome;
  }
  void state(std::span<float> out) const { inner_.state(out); }
  [[nodiscard]] std::span<const decpomdp::Metric> metrics() const noexcept { return inner_.metrics(); }
  [[nodiscard]] const dm::DecPomdpEnv& inner() const noexcept { return inner_; }

 private:
  [[nodiscard]] std::size_t horizon() const noexcept { return inner_.options().horizon; }
  void write(std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    for (std::size_t i = 0; i < num_agents(); ++i) out[i * size_ + nodes_[i]] = 1.0f;
  }

  dm::DecPomdpEnv inner_;
  std::vector<std::size_t> nodes_;
  std::size_t size_ = 0;
  std::vector<float> inner_obs_;
};
static_assert(decpomdp::MaskedEnvironment<HistoryEnv>);
static_assert(decpomdp::ReportsMetrics<HistoryEnv>);

// The observation an agent gets at tree node @p node (depth @p t, last observation
// @p last, -1 at the root): for `last`, the layout of DecPomdpEnv with observe_time_step.
void encode(const dm::DecPomdpEnv& env, std::size_t t, int last, std::span<float> out) {
  std::fill(out.begin(), out.end(), 0.0f);
  const std::size_t time_offset = env.observation_size() - (env.options().horizon + 1);
  if (last >= 0) out[static_cast<std::size_t>(last)] = 1.0f;
  out[time_offset + t] = 1.0f;
}
void encode(const HistoryEnv&, std::size_t node, std::span<float> out) {
  std::fill(out.begin(), out.end(), 0.0f);
  out[node] = 1.0f;
}

const dm::DecPomdpEnv& inner(const dm::DecPomdpEnv& env) { return env; }
const dm::DecPomdpEnv& inner(const HistoryEnv& env) { return env.inner(); }

// The greedy actions of the trained actors at every node of every agent's policy tree.
template <class Env>
dm::JointPolicy extract(const decpomdp::train::Policy& policy, const Env& env) {
  const dm::DecPomdp& m = inner(env).model();
  const std::size_t n = m.num_agents();
  const std::size_t horizon = inner(env).options().horizon;
  const std::size_t size = env.observation_size();
  std::vector<std::uint8_t> masks(n * env.max_action_count());
  env.action_mask(masks);
  std::vector<float> rows(n * size);
  std::vector<int> actions(n);
  decpomdp::Rng unused{0};
  dm::JointPolicy joint;
  for (std::size_t i = 0; i < n; ++i) {
    dm::PolicyTree tree(horizon, m.num_observations(i));
    for (std::size_t t = 0; t < horizon; ++t) {
      for (std::size_t node = tree.depth_begin(t); node < tree.depth_begin(t + 1); ++node) {
        // The last observation of a node below the root is its index among its siblings.
        const int last = t == 0 ? -1 : static_cast<int>((node - 1) % m.num_observations(i));
        // Every row of the block gets agent i's observation; only row i's action is kept
        // (the rows of the other agents matter only to their own actors).
        for (std::size_t j = 0; j < n; ++j) {
          const std::span<float> row = std::span<float>(rows).subspan(j * size, size);
          if constexpr (std::is_same_v<Env, HistoryEnv>) encode(env, node, row);
          else encode(env, t, last, row);
        }
        policy.act(rows, masks, actions, unused, /*greedy=*/true);
        tree.set_action(node, actions[i]);
      }
    }
    joint.push_back(std::move(tree));
  }
  return joint;
}

// A trained run: its summary and the greedy joint policy read back from the actors.
struct Trained {
  std::shared_ptr<const dm::DecPomdp> model;
  double discount = 1.0;
  decpomdp::train::Summary summary;
  dm::JointPolicy learned;
};

Trained train_policy(const TrainArgs& a) {
  Trained t;
  t.model = std::make_shared<const dm::DecPomdp>(dm::load_dpomdp(a.file));
  t.discount = a.discount.value_or(t.model->discount());
  if (!(t.discount >= 0.0 && t.discount <= 1.0)) throw std::invalid_argument("--discount must be in [0, 1]");
  dm::DecPomdpEnvOptions env_options;
  env_options.horizon = a.horizon;
  env_options.at_horizon = dm::HorizonEnd::terminate;  // the horizon is part of the problem
  env_options.observe_time_step = a.memory == "last";
  const dm::DecPomdpEnv env(t.model, env_options);

  // The algorithm's hyperparameters: PPO's preset, or the value learners' defaults; then
  // the discount and the --set overrides.
  const auto configure = [&]<class A>(std::type_identity<A>) {
    typename A::config_type config;
    if constexpr (std::is_same_v<typename A::config_type, decpomdp::ppo::Config>) {
      config = decpomdp::ppo::preset(a.preset);
    } else if (a.preset != "default") {
      throw std::invalid_argument("--preset applies to mappo and ippo only, not " + a.algo);
    }
    config.gamma = t.discount;
    for (const std::string& item : a.set) {
      try {
        decpomdp::reflect::apply_setting(config, item);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--set ") + e.what());
      }
    }
    return config;
  };
  decpomdp::train::Options options;
  options.seed = a.seed;
  options.threads = a.threads;
  options.output_dir = a.out;
  options.overwrite = true;
  options.progress = decpomdp::train::ProgressMode::none;
  options.eval_interval = 0;

  const auto run = [&]<class E>(const E& e) {
    decpomdp::with_any_algorithm(a.algo, [&]<class A>(std::type_identity<A> algorithm) {
      const auto config = configure(algorithm);
      decpomdp::train::Trainer<E, A> trainer(std::vector<E>(config.num_envs, e), {}, config, options);
      if constexpr (decpomdp::SpreadsOver<A>) {
        trainer.spread_over(program::Processes::group());
      } else if (program::Processes::group().size() > 1) {
        throw std::invalid_argument(a.algo + " runs in one process only (start it without mpirun)");
      }
      t.summary = trainer.run(decpomdp::Budget{a.steps});
      t.learned = extract(trainer.policy(), e);
    });
  };
  if (a.memory == "history") run(HistoryEnv(env));
  else if (a.memory == "last") run(env);
  else throw std::invalid_argument("--memory must be last or history, got " + a.memory);
  return t;
}

}  // namespace

int train(const TrainArgs& a) {
  const auto six = [&](double v) { return a.format(v); };
  const auto start = std::chrono::steady_clock::now();
  const Trained trained = train_policy(a);
  const decpomdp::train::Summary& summary = trained.summary;
  const dm::JointPolicy& learned = trained.learned;
  const dm::DecPomdp* model = trained.model.get();
  const double discount = trained.discount;
  if (summary.status == "interrupted") {
    std::cerr << "dpomdp: training interrupted after " << summary.timesteps << " timesteps; nothing evaluated\n";
    return 130;
  }
  if (program::Processes::group().rank() != 0) return 0;  // rank 0 reports
  const double train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double value = dm::evaluate(*model, learned, a.horizon, discount);
  std::optional<dm::Solution> best;
  if (!a.skip_optimum) {
    dm::ExactOptions exact;
    exact.discount = discount;
    best = dm::solve_exact(*model, a.horizon, exact);
  }

  if (a.json) {
    nlohmann::json j;
    j["problem"] = a.file;
    j["algorithm"] = a.algo;
    j["horizon"] = a.horizon;
    j["memory"] = a.memory;
    j["discount"] = discount;
    j["seed"] = a.seed;
    j["timesteps"] = summary.timesteps;
    j["train_seconds"] = train_seconds;
    j["value"] = value;
    j["policies"] = dm::joint_policy_to_json(*model, learned, a.horizon);
    if (best) {
      j["optimum"] = best->value;
      j["optimum_proven"] = best->optimal;
      j["gap"] = best->value - value;
    }
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.2f", train_seconds);
  std::cout << "problem: " << a.file << "\nalgorithm: " << a.algo << "\nmemory: " << a.memory
            << "\nhorizon: " << a.horizon
            << "\nseed: " << a.seed << "\ntimesteps: " << summary.timesteps << "\ntime: " << seconds << " s"
            << "\nvalue: " << six(value) << '\n';
  if (best) {
    std::cout << "optimum: " << six(best->value) << (best->optimal ? "" : " (not proven optimal)")
              << "\ngap: " << six(best->value - value) << '\n';
  }
  for (std::size_t i = 0; i < learned.size(); ++i) {
    std::cout << "policy of agent " << model->agent_label(i) << ":\n"
              << dm::format_policy(*model, learned[i], i, a.horizon);
  }
  return 0;
}

int compare(const CompareArgs& c) {
  if (c.out.empty()) throw std::invalid_argument("--out is required");
  if (c.seeds == 0) throw std::invalid_argument("--seeds must be at least 1");
  if (c.algos.empty()) throw std::invalid_argument("--algos: no algorithm given");
  namespace fs = std::filesystem;
  decpomdp::train::Comparison comparison;
  comparison.environment = "dpomdp";
  comparison.metrics = {{"value", "value"}, {"optimal", "optimal %"}};
  comparison.tasks = {fs::path(c.train.file).stem().string() + "-h" + std::to_string(c.train.horizon)};
  std::optional<dm::Solution> best;
  const auto add_run = [&](decpomdp::train::ComparisonRow& row, double value) {
    const bool optimal = best && std::abs(best->value - value) <= 1e-6 * std::max(1.0, std::abs(best->value));
    row.episodes.push_back({{{value}, {optimal ? 100.0 : 0.0}}});
  };
  std::vector<decpomdp::train::Curve> returns;
  for (const std::string& algo : c.algos) {
    decpomdp::train::ComparisonRow& row = comparison.rows.emplace_back();
    row.name = algo;
    row.learned = true;
    std::vector<fs::path> dirs;
    for (std::uint64_t seed = 1; seed <= c.seeds; ++seed) {
      TrainArgs a = c.train;
      a.algo = algo;
      a.seed = seed;
      a.out = (fs::path(c.out) / algo / ("seed-" + std::to_string(seed))).string();
      const Trained t = train_policy(a);
      if (t.summary.status == "interrupted") {
        std::cerr << "dpomdp: training interrupted; nothing compared\n";
        return 130;
      }
      if (!best) {
        dm::ExactOptions exact;
        exact.discount = t.discount;
        best = dm::solve_exact(*t.model, a.horizon, exact);
      }
      const double value = dm::evaluate(*t.model, t.learned, a.horizon, t.discount);
      add_run(row, value);
      row.timesteps.push_back(t.summary.timesteps);
      dirs.emplace_back(a.out);
      if (program::Processes::group().rank() == 0) {
        std::cerr << "compare: " << algo << " seed " << seed << ": value " << c.train.format(value) << "\n";
      }
    }
    returns.push_back(decpomdp::train::seed_band(algo, dirs, "mean_return", 10));
  }
  if (program::Processes::group().rank() != 0) return 0;  // rank 0 writes
  decpomdp::train::ComparisonRow& optimum = comparison.rows.emplace_back();
  optimum.name = best->optimal ? "optimum" : "best found";
  for (std::uint64_t seed = 1; seed <= c.seeds; ++seed) add_run(optimum, best->value);

  const fs::path out = c.out;
  nlohmann::ordered_json summary;
  summary["problem"] = c.train.file;
  summary["horizon"] = c.train.horizon;
  summary["memory"] = c.train.memory;
  summary["steps"] = c.train.steps;
  summary["optimum"] = best->value;
  summary["optimum_proven"] = best->optimal;
  summary["confidence"] = comparison.confidence;
  summary["rows"] = decpomdp::train::comparison_rows_json(comparison);
  for (std::size_t r = 0; r < c.algos.size(); ++r) {
    nlohmann::json values = nlohmann::json::array();
    for (const auto& run : comparison.rows[r].episodes) values.push_back(run[0][0][0]);
    summary["rows"][r]["values_by_seed"] = values;
  }
  const std::string table = decpomdp::train::comparison_table(comparison);
  fs::create_directories(out);
  decpomdp::io::write_text_atomically(out / "compare.json", summary.dump(2) + "\n");
  decpomdp::io::write_text_atomically(out / "marl_eval.json", decpomdp::train::marl_eval_json(comparison).dump() + "\n");
  decpomdp::io::write_text_atomically(out / "table.md", table);
  decpomdp::train::write_charts_svg(out / "curves.svg", {{"training return (10-iteration mean)", "timesteps", returns},
                                                         decpomdp::train::profile_chart(comparison, 0)});
  std::cout << table << "optimum: " << c.train.format(best->value) << (best->optimal ? "" : " (not proven optimal)")
            << "\nfiles: " << (out / "compare.json").string() << ", " << (out / "marl_eval.json").string() << ", "
            << (out / "curves.svg").string() << ", " << (out / "table.md").string() << "\n";
  return 0;
}

}  // namespace dpomdp_train
