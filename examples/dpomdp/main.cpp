// dpomdp: inspect, solve and evaluate explicit Dec-POMDPs in the .dpomdp format.
//
//   dpomdp info FILE [--json]
//   dpomdp solve FILE --horizon H [--method exact|jesp] [--restarts K] [--seed S]
//                [--discount G] [--max-evaluations N] [--json]
//
// solve --method exact stops after --max-evaluations best-response computations (default
// 10^6, 0: no limit) and then says that optimality is not proven and prints an upper bound.
//   dpomdp evaluate FILE --policy POLICY.json --horizon H [--discount G] [--json]
//   dpomdp train FILE --horizon H [--algo mappo|ippo|vdn|qmix] [--memory last|history] [--steps N] [--seed S] [--threads T]
//                [--preset NAME] [--set FIELD=VALUE]... [--discount G] [--out DIR]
//                [--no-optimum] [--json]
//   dpomdp compare FILE --horizon H [--algos mappo,ippo] [--seeds K] --out DIR [the flags of train but
//                --algo, --seed, --out, --no-optimum, --json]
//
// Values print with six decimals. The discount is the file's unless --discount is given
// (the literature reports undiscounted values: --discount 1). Errors print one line,
// "dpomdp: ...", and exit with status 1 (2 for a bad command line).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <decpomdp/algorithm_names.hpp>
#include <decpomdp/model.hpp>

#include "processes.hpp"
#include "train.hpp"
#include "whole_number.hpp"

namespace {

namespace dm = decpomdp::model;

// Six decimals, after rounding away floating-point noise at the ninth: an exact value such
// as 5.1908125 (a tie at the seventh decimal) then rounds half to even, to 5.190812,
// whatever its last binary digit.
std::string six_decimals(double value) {
  if (!std::isfinite(value)) return value > 0 ? "inf" : (value < 0 ? "-inf" : "nan");
  char nine[64];
  std::snprintf(nine, sizeof nine, "%.9f", value);
  std::string text = nine;
  const std::size_t point = text.find('.');
  const std::string tail = text.substr(point + 7);  // the 7th to 9th decimals
  std::string kept = text.substr(0, point + 7);
  const bool negative = kept.front() == '-';
  bool up = tail > "500";
  if (tail == "500") up = ((kept.back() - '0') % 2) == 1;
  if (up) {  // add one unit in the sixth decimal to the digits kept
    std::size_t k = kept.size();
    while (k-- > 0) {
      if (kept[k] == '.' || kept[k] == '-') continue;
      if (kept[k] == '9') {
        kept[k] = '0';
        continue;
      }
      ++kept[k];
      break;
    }
    if (k == std::string::npos) kept.insert(negative ? 1 : 0, "1");
  }
  if (kept == "-0.000000") kept = "0.000000";
  return kept;
}

std::string plain_number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

nlohmann::json names_or_null(const std::vector<std::string>& names) {
  if (names.front().empty()) return nullptr;
  return names;
}

int info(const std::string& file, bool json) {
  const dm::DecPomdp m = dm::load_dpomdp(file);
  const std::size_t n = m.num_agents();
  if (json) {
    nlohmann::json j;
    j["problem"] = file;
    j["agents"] = n;
    j["states"] = m.num_states();
    j["actions"] = nlohmann::json::array();
    j["observations"] = nlohmann::json::array();
    j["action_names"] = nlohmann::json::array();
    j["observation_names"] = nlohmann::json::array();
    for (std::size_t i = 0; i < n; ++i) {
      j["actions"].push_back(m.num_actions(i));
      j["observations"].push_back(m.num_observations(i));
      j["action_names"].push_back(names_or_null(m.action_names(i)));
      j["observation_names"].push_back(names_or_null(m.observation_names(i)));
    }
    j["joint_actions"] = m.num_joint_actions();
    j["joint_observations"] = m.num_joint_observations();
    j["discount"] = m.discount();
    j["values"] = m.values() == dm::ValueKind::cost ? "cost" : "reward";
    j["agent_names"] = names_or_null(m.agent_names());
    j["state_names"] = names_or_null(m.state_names());
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << "problem: " << file << '\n' << "agents: " << n << '\n' << "states: " << m.num_states() << '\n';
  std::cout << "actions:";
  for (std::size_t i = 0; i < n; ++i) std::cout << ' ' << m.num_actions(i);
  std::cout << "\nobservations:";
  for (std::size_t i = 0; i < n; ++i) std::cout << ' ' << m.num_observations(i);
  std::cout << "\njoint actions: " << m.num_joint_actions() << "\njoint observations: " << m.num_joint_observations()
            << "\ndiscount: " << plain_number(m.discount())
            << "\nvalues: " << (m.values() == dm::ValueKind::cost ? "cost" : "reward") << '\n';
  const auto list = [](const std::vector<std::string>& names) {
    if (names.front().empty()) return std::string("(unnamed)");
    std::string text;
    for (const std::string& name : names) text += (text.empty() ? "" : " ") + name;
    return text;
  };
  for (std::size_t i = 0; i < n; ++i) {
    std::cout << "agent " << m.agent_label(i) << ": actions " << list(m.action_names(i)) << "; observations "
              << list(m.observation_names(i)) << '\n';
  }
  return 0;
}

void print_policies(const dm::DecPomdp& m, const dm::JointPolicy& policies, std::size_t horizon) {
  for (std::size_t i = 0; i < policies.size(); ++i) {
    std::cout << "policy of agent " << m.agent_label(i) << ":\n" << dm::format_policy(m, policies[i], i, horizon);
  }
}

struct SolveArgs {
  std::string file;
  std::size_t horizon = 0;
  std::string method = "exact";
  std::size_t restarts = 10;
  std::uint64_t seed = 0;
  std::optional<double> discount;
  std::size_t max_evaluations = 1000000;
  bool json = false;
};

int solve(const SolveArgs& a) {
  const dm::DecPomdp m = dm::load_dpomdp(a.file);
  dm::Solution s;
  if (a.method == "exact") {
    dm::ExactOptions options;
    options.discount = a.discount;
    options.seed = a.seed;
    options.jesp_restarts = a.restarts;
    options.max_evaluations = a.max_evaluations;
    s = dm::solve_exact(m, a.horizon, options);
  } else {
    dm::JespOptions options;
    options.discount = a.discount;
    options.seed = a.seed;
    options.restarts = a.restarts;
    s = dm::solve_jesp(m, a.horizon, options);
  }
  if (s.policies.empty()) {
    throw std::runtime_error("no joint policy was completed within --max-evaluations " +
                             std::to_string(a.max_evaluations) + " (upper bound " + six_decimals(s.upper_bound) + ")");
  }
  if (a.json) {
    nlohmann::json j;
    j["problem"] = a.file;
    j["method"] = s.method;
    j["horizon"] = s.horizon;
    j["discount"] = s.discount;
    j["value"] = s.value;
    j["optimal"] = s.optimal;
    j["upper_bound"] = std::isfinite(s.upper_bound) ? nlohmann::json(s.upper_bound) : nlohmann::json(nullptr);
    j["evaluations"] = s.stats.evaluations;
    j["restarts"] = s.stats.restarts;
    j["restart_values"] = s.stats.restart_values;
    j["seconds"] = s.stats.seconds;
    j["policies"] = dm::joint_policy_to_json(m, s.policies, s.horizon);
    std::cout << j.dump(2) << '\n';
    return 0;
  }
  std::cout << "problem: " << a.file << "\nmethod: " << s.method << "\nhorizon: " << s.horizon
            << "\ndiscount: " << plain_number(s.discount) << "\nvalue: " << six_decimals(s.value) << '\n';
  if (s.method == "exact") {
    std::cout << "optimal: " << (s.optimal ? "yes" : "not proven (the evaluation budget ran out)") << '\n';
    if (!s.optimal) std::cout << "upper bound: " << six_decimals(s.upper_bound) << '\n';
  } else {
    std::cout << "optimal: not proven (JESP finds an equilibrium)\n";
    std::cout << "restarts: " << s.stats.restarts << " (best: restart " << s.stats.best_restart << ")\n";
  }
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%.3f", s.stats.seconds);
  std::cout << "evaluations: " << s.stats.evaluations << "\ntime: " << seconds << " s\n";
  print_policies(m, s.policies, s.horizon);
  return 0;
}

int evaluate(const std::string& file, const std::string& policy_file, std::size_t horizon,
             std::optional<double> discount, bool json) {
  const dm::DecPomdp m = dm::load_dpomdp(file);
  std::ifstream in(policy_file);
  if (!in) throw std::runtime_error(policy_file + ": cannot open the policy file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(policy_file + ": not valid JSON (" + e.what() + ")");
  }
  dm::JointPolicy policies;
  try {
    policies = dm::joint_policy_from_json(m, j, horizon);
  } catch (const dm::PolicyError& e) {
    throw std::runtime_error(policy_file + ": " + e.what());
  }
  const double value = dm::evaluate(m, policies, horizon, discount);
  const double g = discount.value_or(m.discount());
  if (json) {
    std::cout << nlohmann::json{{"problem", file}, {"horizon", horizon}, {"discount", g}, {"value", value}}.dump(2) << '\n';
    return 0;
  }
  std::cout << "problem: " << file << "\nhorizon: " << horizon << "\ndiscount: " << plain_number(g)
            << "\nvalue: " << six_decimals(value) << '\n';
  print_policies(m, policies, horizon);
  return 0;
}

// A horizon is a whole number of steps, at least 1.
const CLI::Validator at_least_one(
    [](std::string& text) {
      const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
      return digits && text.find_first_not_of('0') != std::string::npos ? std::string()
                                                                           : "must be a whole number of at least 1, got " + text;
    },
    "H >= 1");

// CLI11 reports some errors over several lines; keep the first, as one line.
std::string first_line(const std::string& text) {
  const std::size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Inspect, solve and evaluate explicit Dec-POMDPs (.dpomdp files)", "dpomdp"};
  app.require_subcommand(1);

  std::string info_file;
  bool info_json = false;
  CLI::App* info_cmd = app.add_subcommand("info", "Counts of states, actions and observations per agent, discount");
  info_cmd->add_option("file", info_file, "The .dpomdp file")->required();
  info_cmd->add_flag("--json", info_json, "Print JSON");

  SolveArgs solve_args;
  double solve_discount = 1.0;
  CLI::App* solve_cmd = app.add_subcommand("solve", "Plan a joint policy for a finite horizon; print its value and trees");
  solve_cmd->add_option("file", solve_args.file, "The .dpomdp file")->required();
  solve_cmd->add_option("--horizon,-H", solve_args.horizon, "Decision steps")->required()->check(at_least_one);
  solve_cmd->add_option("--method", solve_args.method, "exact (branch and bound) or jesp")
      ->check(CLI::IsMember({"exact", "jesp"}))
      ->capture_default_str();
  solve_cmd->add_option("--restarts", solve_args.restarts, "JESP restarts (for exact: the first lower bound)")
      ->capture_default_str()
      ->check(decpomdp_tools::whole_number(false));
  solve_cmd->add_option("--seed", solve_args.seed, "Seed of the JESP starting policies")
      ->capture_default_str()
      ->check(decpomdp_tools::whole_number(false));
  CLI::Option* solve_discount_opt =
      solve_cmd->add_option("--discount", solve_discount, "Discount instead of the file's")->check(CLI::Range(0.0, 1.0));
  solve_cmd->add_option("--max-evaluations", solve_args.max_evaluations,
                        "Exact: stop after this many bound computations, then print the best policy and an upper bound (0: no limit)")
      ->capture_default_str()
      ->check(decpomdp_tools::whole_number(false));
  solve_cmd->add_flag("--json", solve_args.json, "Print JSON (keys value, method, horizon, policies, ...)");

  std::string eval_file;
  std::string eval_policy;
  std::size_t eval_horizon = 0;
  double eval_discount = 1.0;
  bool eval_json = false;
  CLI::App* eval_cmd = app.add_subcommand("evaluate", "The exact value of a joint policy read from JSON");
  eval_cmd->add_option("file", eval_file, "The .dpomdp file")->required();
  eval_cmd->add_option("--policy", eval_policy, "JSON policy (the output of solve --json, or its policies array)")
      ->required();
  eval_cmd->add_option("--horizon,-H", eval_horizon, "Decision steps")->required()->check(at_least_one);
  CLI::Option* eval_discount_opt =
      eval_cmd->add_option("--discount", eval_discount, "Discount instead of the file's")->check(CLI::Range(0.0, 1.0));
  eval_cmd->add_flag("--json", eval_json, "Print JSON");

  // The flags of one training run, shared by `train` and `compare`; returns --discount.
  const auto add_run_flags = [&](CLI::App* cmd, dpomdp_train::TrainArgs& args, double& discount) {
    cmd->add_option("file", args.file, "The .dpomdp file")->required();
    cmd->add_option("--horizon,-H", args.horizon, "Decision steps of an episode")->required()->check(at_least_one);
    cmd->add_option("--memory", args.memory,
                    "What an agent observes: last (its last observation and the step) or history (its whole observation history)")
        ->check(CLI::IsMember({"last", "history"}))
        ->capture_default_str();
    cmd->add_option("--steps", args.steps, "Training budget in joint steps")
        ->capture_default_str()
        ->check(decpomdp_tools::whole_number(false));
    cmd->add_option("--threads", args.threads, "Worker threads (results do not depend on them)")
        ->capture_default_str()
        ->check(decpomdp_tools::whole_number(true));
    cmd->add_option("--preset", args.preset, "Hyperparameter preset: default or paper_table2")->capture_default_str();
    cmd->add_option("--set", args.set, "Override a hyperparameter, FIELD=VALUE (repeatable)");
    return cmd->add_option("--discount", discount, "Discount instead of the file's (also PPO's gamma)")
        ->check(CLI::Range(0.0, 1.0));
  };

  dpomdp_train::TrainArgs train_args;
  double train_discount = 1.0;
  CLI::App* train_cmd =
      app.add_subcommand("train", "Train MAPPO, IPPO, VDN or QMIX on the sampled problem; print the greedy policy's exact value and the optimum");
  CLI::Option* train_discount_opt = add_run_flags(train_cmd, train_args, train_discount);
  train_cmd->add_option("--algo", train_args.algo, "mappo, ippo, vdn or qmix")
      ->check(CLI::IsMember(decpomdp::algorithm_name_list()))
      ->capture_default_str();
  train_cmd->add_option("--seed", train_args.seed, "Run seed")->capture_default_str()->check(decpomdp_tools::whole_number(false));
  train_cmd->add_option("--out", train_args.out, "Run folder for config.json, progress.csv, policy.ckpt (default: none)");
  train_cmd->add_flag("--no-optimum", train_args.skip_optimum, "Do not compute the exact optimum");
  train_cmd->add_flag("--json", train_args.json, "Print JSON (keys value, optimum, gap, policies, ...)");

  dpomdp_train::CompareArgs compare_args;
  double compare_discount = 1.0;
  CLI::App* compare_cmd = app.add_subcommand(
      "compare", "Train algorithms with seeds 1..K; table of the greedy policies' exact values with intervals, and the optimum");
  CLI::Option* compare_discount_opt = add_run_flags(compare_cmd, compare_args.train, compare_discount);
  compare_cmd->add_option("--algos", compare_args.algos, "Comma-separated algorithms (" + decpomdp::known_algorithms() + ")")
      ->delimiter(',')
      ->check(CLI::IsMember(decpomdp::algorithm_name_list()))
      ->default_val(std::vector<std::string>{"mappo", "ippo"});
  compare_cmd->add_option("--seeds", compare_args.seeds, "Training seeds per algorithm (1..K)")
      ->capture_default_str()
      ->check(decpomdp_tools::whole_number(true));
  compare_cmd->add_option("--out", compare_args.out, "Comparison folder (runs in OUT/<algo>/seed-<s>)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "dpomdp: " << first_line(e.what()) << " (see dpomdp --help)\n";
    return 2;
  }

  std::unique_ptr<program::Processes> processes;  // under mpirun: `train` spread over the ranks
  try {
    processes = std::make_unique<program::Processes>(argc, argv);
    if (*info_cmd) return info(info_file, info_json);
    if (*solve_cmd) {
      if (*solve_discount_opt) solve_args.discount = solve_discount;
      return solve(solve_args);
    }
    if (*train_cmd) {
      if (*train_discount_opt) train_args.discount = train_discount;
      train_args.format = six_decimals;
      return dpomdp_train::train(train_args);
    }
    if (*compare_cmd) {
      if (*compare_discount_opt) compare_args.train.discount = compare_discount;
      compare_args.train.format = six_decimals;
      return dpomdp_train::compare(compare_args);
    }
    std::optional<double> discount;
    if (*eval_discount_opt) discount = eval_discount;
    return evaluate(eval_file, eval_policy, eval_horizon, discount, eval_json);
  } catch (const std::exception& e) {
    std::cerr << "dpomdp: " << first_line(e.what()) << '\n';
    program::Processes::end_all_after_error(1);
    return 1;
  }
}
