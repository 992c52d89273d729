// A learning algorithm written outside the library (REINFORCE with a baseline, in
// reinforce.hpp) trained, checkpointed, resumed, deployed and compared with MAPPO through
// the library, without touching the library's code.
//
//   custom_algorithm [--budget 40960] [--seeds 3] [--output runs/custom_algorithm] [--threads 2]
//
// Prints each algorithm's greedy evaluation return over the seeds (mean with a 95 %
// bootstrap interval), whether a run stopped halfway and resumed from its checkpoint ends
// exactly as the uninterrupted one, and whether the policy file reproduces the evaluation.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <decpomdp/mappo.hpp>
#include <decpomdp/stats.hpp>

#include "reinforce.hpp"
#include "ring.hpp"

static_assert(decpomdp::explain_algorithm<reinforce::Reinforce, ring::RingEnv>());

namespace {

namespace train = decpomdp::train;

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Trains algorithm A for `budget` joint steps (after resuming `resume` when given) and
// returns the summary.
template <class A>
train::Summary train_run(typename A::config_type config, train::Options options, std::uint64_t budget,
                         const std::filesystem::path& resume = {}) {
  const std::vector<ring::RingEnv> train_envs(config.num_envs, ring::make_env(3));
  const std::vector<ring::RingEnv> eval_envs(2, ring::make_env(3));
  train::Trainer<ring::RingEnv, A> trainer(train_envs, eval_envs, config, options);
  if (!resume.empty()) trainer.resume(resume);
  return trainer.run(decpomdp::Budget{budget});
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t budget = 40960;
  std::uint64_t seeds = 3;
  std::filesystem::path output = "runs/custom_algorithm";
  train::Options options;
  options.threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string_view flag = argv[i];
    if (flag == "--budget") budget = std::strtoull(argv[i + 1], nullptr, 10);
    else if (flag == "--seeds") seeds = std::strtoull(argv[i + 1], nullptr, 10);
    else if (flag == "--output") output = argv[i + 1];
    else if (flag == "--threads") options.threads = std::strtoull(argv[i + 1], nullptr, 10);
    else {
      std::fprintf(stderr, "custom_algorithm: unknown option %s (use --budget N, --seeds K, --output DIR, --threads T)\n",
                   argv[i]);
      return 1;
    }
  }
  options.overwrite = true;  // an example may be run again into the same folder
  options.progress = train::ProgressMode::none;
  options.eval_interval = 10;
  options.eval_episodes = 20;
  options.checkpoint_interval = 10;

  reinforce::Config reinforce_config;
  decpomdp::ppo::Config mappo_config = decpomdp::ppo::preset("default");
  mappo_config.num_envs = 8;
  mappo_config.batch_size = 1024;
  mappo_config.actor_learning_rate = 1e-3;
  mappo_config.critic_learning_rate = 1e-3;
  try {
    // The comparison: the final greedy evaluation return of every seed.
    decpomdp::stats::ScoreTable reinforce_scores(1), mappo_scores(1);
    for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
      options.seed = seed;
      options.output_dir = output / "reinforce" / ("seed-" + std::to_string(seed));
      reinforce_scores[0].push_back(train_run<reinforce::Reinforce>(reinforce_config, options, budget).evaluation->greedy.mean_return);
      options.output_dir = output / "mappo" / ("seed-" + std::to_string(seed));
      mappo_scores[0].push_back(train_run<decpomdp::MAPPO>(mappo_config, options, budget).evaluation->greedy.mean_return);
    }
    options.seed = 1;
    options.output_dir = output / "untrained";
    const double untrained = train_run<reinforce::Reinforce>(reinforce_config, options, 0).evaluation->greedy.mean_return;
    std::printf("timesteps: %llu per run, %llu seeds\n", static_cast<unsigned long long>(budget),
                static_cast<unsigned long long>(seeds));
    std::printf("untrained: greedy return %.3f\n", untrained);
    for (const auto& [name, scores] : {std::pair{"reinforce", &reinforce_scores}, std::pair{"mappo", &mappo_scores}}) {
      const decpomdp::stats::Aggregate a = decpomdp::stats::aggregate(*scores);
      std::printf("%s: greedy return %.3f [%.3f, %.3f]\n", name, a.mean.value, a.mean.interval.low, a.mean.interval.high);
    }
    const bool learned = decpomdp::stats::aggregate(reinforce_scores).mean.interval.low > untrained;
    std::printf("reinforce learned (interval above the untrained return): %s\n", learned ? "yes" : "no");

    // Exact resume: seed 1 again, stopped halfway and resumed from its newest checkpoint.
    options.output_dir = output / "resumed";
    train_run<reinforce::Reinforce>(reinforce_config, options, budget / 2);
    const train::Summary resumed = train_run<reinforce::Reinforce>(reinforce_config, options, budget, options.output_dir);
    const std::filesystem::path uninterrupted = output / "reinforce" / "seed-1";
    const bool same = read_file(resumed.policy) == read_file(uninterrupted / "policy.ckpt") &&
                      read_file(std::filesystem::path(options.output_dir) / "progress.csv") == read_file(uninterrupted / "progress.csv");
    std::printf("resumed run matches the uninterrupted one: %s\n", same ? "yes" : "no");

    // Deployment: the policy file alone, on the evaluation's fixed episodes.
    const auto policy = train::Policy::load(uninterrupted / "policy.ckpt");
    const auto deployed = train::evaluate(policy, std::vector<ring::RingEnv>(2, ring::make_env(3)),
                                          options.eval_episodes, /*greedy=*/true, options.eval_seed);
    std::printf("policy file reproduces the evaluation: %s\n",
                deployed.mean_return == reinforce_scores[0][0] ? "yes" : "no");
    return same && learned ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "custom_algorithm: %s\n", e.what());
    return 1;
  }
}
