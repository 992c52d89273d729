#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "common.hpp"
#include "ring.hpp"

using namespace testing;
namespace train = decpomdp::train;
using decpomdp::Budget;

namespace {

// 8 iterations of 256 timesteps.
constexpr std::uint64_t full = 2048;

// The reference: an uninterrupted run.
const std::string& reference_progress() {
  static const std::string text = [] {
    const fs::path dir = fresh_dir("reference");
    goals_trainer(small_options(dir)).run(Budget{full});
    std::string t = read_text(dir / "progress.csv");
    fs::remove_all(dir);
    return t;
  }();
  return text;
}

}  // namespace

TEST_CASE("Same seed and threads give an identical progress.csv, also across thread counts", "[train]") {
  const fs::path one = fresh_dir("one"), two = fresh_dir("two"), other = fresh_dir("other");
  goals_trainer(small_options(one, 1, 1)).run(Budget{full});
  goals_trainer(small_options(two, 1, 2)).run(Budget{full});
  goals_trainer(small_options(other, 2, 1)).run(Budget{full});
  const std::string a = read_text(one / "progress.csv");
  CHECK(count_lines(a) == 9);  // header + 8 iterations
  CHECK(a == reference_progress());
  CHECK(a == read_text(two / "progress.csv"));
  CHECK(a != read_text(other / "progress.csv"));
  // Wall-clock columns live in timing.csv, never in progress.csv.
  CHECK(a.find("steps_per_second") == std::string::npos);
  const std::string timing = read_text(one / "timing.csv");
  CHECK(timing.rfind("iteration,timesteps,elapsed_seconds,collect_seconds,update_seconds,eval_seconds,steps_per_second\n",
                     0) == 0);
  CHECK(count_lines(timing) == 9);
  for (const auto& d : {one, two, other}) fs::remove_all(d);
}

TEST_CASE("progress.csv has the documented columns, metrics included", "[train]") {
  const std::string& text = reference_progress();
  const std::string header = text.substr(0, text.find('\n'));
  CHECK(header ==
        "iteration,timesteps,episodes,iteration_episodes,mean_return,min_return,max_return,mean_length,mean_success,"
        "policy_loss,value_loss,entropy,approx_kl,clip_fraction,actor_grad_norm,critic_grad_norm,explained_variance,"
        "epochs,eval_greedy_mean_return,eval_greedy_mean_length,eval_greedy_mean_success,eval_sampled_mean_return,"
        "eval_sampled_mean_length,eval_sampled_mean_success");
  // Evaluations every second iteration: the row of iteration 1 ends with six empty cells,
  // the row of iteration 2 does not.
  const std::size_t row1 = text.find('\n') + 1, row2 = text.find('\n', row1) + 1;
  const std::string first = text.substr(row1, row2 - row1 - 1);
  const std::string second = text.substr(row2, text.find('\n', row2) - row2);
  CHECK(first.rfind("1,256,", 0) == 0);
  CHECK(first.substr(first.size() - 6) == ",,,,,,");
  CHECK(second.rfind("2,512,", 0) == 0);
  CHECK(second.back() != ',');
}

TEST_CASE("A run resumed from a checkpoint is bit-identical to an uninterrupted one", "[train]") {
  const fs::path dir = fresh_dir("resume");
  const auto options = small_options(dir);
  const train::Summary first = goals_trainer(options).run(Budget{1024});
  CHECK(first.status == "completed");
  CHECK(first.iterations == 4);
  CHECK(fs::exists(train::checkpoint_path(dir, 4)));
  auto resumed = goals_trainer(options);
  resumed.resume(dir);
  const train::Summary second = resumed.run(Budget{full});
  CHECK(second.iterations == 8);
  CHECK(read_text(dir / "progress.csv") == reference_progress());
  CHECK(count_lines(read_text(dir / "timing.csv")) == 9);
  // The final networks equal an uninterrupted run's.
  const fs::path again = fresh_dir("resume_reference");
  auto uninterrupted = goals_trainer(small_options(again));
  uninterrupted.run(Budget{full});
  CHECK(resumed.learner().actors().net(0).parameters == uninterrupted.learner().actors().net(0).parameters);
  CHECK(resumed.learner().critic(0).parameters == uninterrupted.learner().critic(0).parameters);
  fs::remove_all(dir);
  fs::remove_all(again);
}

TEST_CASE("A recurrent run resumed from a checkpoint mid-episode is bit-identical to an uninterrupted one",
          "[train][recurrent]") {
  // Goals episodes run on across iterations, so the checkpoint holds the networks' states.
  decpomdp::ppo::Config c = small_config();
  c.recurrent = 8;
  c.critic_recurrent = 4;
  c.recurrent_chunk = 16;
  c.minibatch_size = 128;
  const fs::path dir = fresh_dir("resume_recurrent"), again = fresh_dir("resume_recurrent_reference");
  goals_trainer(small_options(dir), c).run(Budget{1024});
  auto resumed = goals_trainer(small_options(dir), c);
  resumed.resume(dir);
  resumed.run(Budget{full});
  auto uninterrupted = goals_trainer(small_options(again), c);
  uninterrupted.run(Budget{full});
  CHECK(read_text(dir / "progress.csv") == read_text(again / "progress.csv"));
  CHECK(resumed.learner().actors().net(0).parameters == uninterrupted.learner().actors().net(0).parameters);
  CHECK(resumed.learner().critic(0).parameters == uninterrupted.learner().critic(0).parameters);
  fs::remove_all(dir);
  fs::remove_all(again);
}

TEST_CASE("A run over teams of several sizes takes them in turn and resumes bit-identically", "[train][teams]") {
  decpomdp::ppo::Config c = small_config();
  c.recurrent = 8;
  c.recurrent_chunk = 16;
  c.minibatch_size = 128;
  tasks::Goals three, two;
  three.agents = 3;
  two.agents = 2;
  const auto trainer = [&](const fs::path& dir) {
    auto t = goals_trainer<tasks::Goals, decpomdp::IPPO>(small_options(dir), c, three);
    t.rotate_over({std::vector<tasks::Goals>(c.num_envs, two)});
    return t;
  };
  const fs::path dir = fresh_dir("teams"), again = fresh_dir("teams_reference");
  trainer(dir).run(Budget{768});  // iterations 1 to 3, a checkpoint after the second
  auto resumed = trainer(dir);
  resumed.resume(train::checkpoint_path(dir, 2));
  resumed.run(Budget{1024});
  auto uninterrupted = trainer(again);
  uninterrupted.run(Budget{1024});
  const std::string progress = read_text(again / "progress.csv");
  CHECK(read_text(dir / "progress.csv") == progress);
  CHECK(resumed.learner().actors().net(0).parameters == uninterrupted.learner().actors().net(0).parameters);
  CHECK(resumed.learner().critic(0).parameters == uninterrupted.learner().critic(0).parameters);
  // The team column: the own team (0), the pairs (1), in turn.
  std::istringstream lines(progress);
  std::string header, row;
  std::getline(lines, header);
  CHECK(header.substr(header.rfind(',') + 1) == "team");
  std::vector<std::string> teams;
  while (std::getline(lines, row)) teams.push_back(row.substr(row.rfind(',') + 1));
  CHECK(teams == std::vector<std::string>{"0", "1", "0", "1"});
  CHECK(read_text(again / "config.json").find("\"teams\"") != std::string::npos);
  // A checkpoint of the rotation does not resume a run of one team.
  auto one_team = goals_trainer<tasks::Goals, decpomdp::IPPO>(small_options(fresh_dir("teams_one")), c, three);
  CHECK_THROWS_WITH(one_team.resume(dir), Catch::Contains("teams [2] besides its own"));
  CHECK_THROWS_AS(resumed.rotate_over({}), std::logic_error);
  fs::remove_all(dir);
  fs::remove_all(again);
}

TEST_CASE("Resuming from an older checkpoint trims the logs back to it", "[train]") {
  const fs::path dir = fresh_dir("older");
  goals_trainer(small_options(dir)).run(Budget{full});
  auto resumed = goals_trainer(small_options(dir));
  resumed.resume(train::checkpoint_path(dir, 2));
  CHECK(count_lines(read_text(dir / "progress.csv")) == 3);
  resumed.run(Budget{full});
  CHECK(read_text(dir / "progress.csv") == reference_progress());
  fs::remove_all(dir);
}

TEST_CASE("Ctrl-C after an iteration saves a checkpoint and the run resumes seamlessly", "[train]") {
  const fs::path dir = fresh_dir("sigint");
  auto trainer = goals_trainer(small_options(dir));
  train::TrainerCallbacks callbacks;
  callbacks.on_iteration = [](const decpomdp::ppo::IterationReport& r, const train::EvaluationResult*) {
    if (r.iteration == 3) std::raise(SIGINT);
  };
  const train::Summary s = trainer.run(Budget{full}, callbacks);
  CHECK(s.status == "interrupted");
  CHECK(s.iterations == 3);
  CHECK(s.checkpoint == train::checkpoint_path(dir, 3));
  CHECK(fs::exists(s.checkpoint));
  CHECK(fs::exists(dir / "policy.ckpt"));
  CHECK(read_text(dir / "summary.json").find("\"status\": \"interrupted\"") != std::string::npos);
  CHECK(count_lines(read_text(dir / "progress.csv")) == 4);
  auto resumed = goals_trainer(small_options(dir));
  resumed.resume(dir);
  CHECK(resumed.run(Budget{full}).status == "completed");
  CHECK(read_text(dir / "progress.csv") == reference_progress());
  fs::remove_all(dir);
}

TEST_CASE("Ctrl-C in the middle of an iteration drops it and keeps the last complete one", "[train]") {
  const fs::path dir = fresh_dir("midway");
  SignalGoals signalling;
  signalling.countdown = 64 + 30;  // step 30 of the second iteration
  SignalGoals::sent() = false;
  auto trainer = goals_trainer<SignalGoals>(small_options(dir), small_config(), signalling);
  const train::Summary s = trainer.run(Budget{full});
  CHECK(s.status == "interrupted");
  CHECK(s.iterations == 1);
  CHECK(fs::exists(train::checkpoint_path(dir, 1)));
  CHECK(count_lines(read_text(dir / "progress.csv")) == 2);
  auto resumed = goals_trainer<SignalGoals>(small_options(dir));  // countdown off: plain Goals
  resumed.resume(dir);
  resumed.run(Budget{full});
  CHECK(read_text(dir / "progress.csv") == reference_progress());
  fs::remove_all(dir);
}

TEST_CASE("Ctrl-C in the middle of an iteration of a large state finishes the iteration and keeps it", "[train]") {
  const fs::path dir = fresh_dir("midway_large");
  SignalGoals signalling;
  signalling.countdown = 64 + 30;  // step 30 of the second iteration
  SignalGoals::sent() = false;
  train::Options options = small_options(dir);
  options.copied_state_limit = 0;  // every state counts as large: none is copied per iteration
  auto trainer = goals_trainer<SignalGoals>(options, small_config(), signalling);
  const train::Summary s = trainer.run(Budget{full});
  CHECK(s.status == "interrupted");
  CHECK(s.iterations == 2);  // the second iteration ran to its end
  CHECK(fs::exists(train::checkpoint_path(dir, 2)));
  CHECK(count_lines(read_text(dir / "progress.csv")) == 3);
  auto resumed = goals_trainer<SignalGoals>(options);
  resumed.resume(dir);
  resumed.run(Budget{full});
  CHECK(read_text(dir / "progress.csv") == reference_progress());
  fs::remove_all(dir);
}

TEST_CASE("Damaged or mismatched checkpoints are clear errors", "[train]") {
  const fs::path dir = fresh_dir("damaged");
  goals_trainer(small_options(dir)).run(Budget{1024});
  const fs::path file = train::checkpoint_path(dir, 4);
  const std::string good = read_text(file);
  auto write = [&](const std::string& bytes) { std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes; };

  SECTION("a flipped byte") {
    std::string bad = good;
    bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x40);
    write(bad);
    CHECK_THROWS_WITH(goals_trainer(small_options(dir)).resume(dir),
                      Catch::Contains("iteration-00000004.ckpt") && Catch::Contains("checksum mismatch"));
  }
  SECTION("a truncated file") {
    write(good.substr(0, good.size() - 100));
    CHECK_THROWS_WITH(goals_trainer(small_options(dir)).resume(dir), Catch::Contains("truncated"));
  }
  SECTION("other hyperparameters") {
    auto c = small_config();
    c.entropy_coef = 0.02;
    CHECK_THROWS_WITH(goals_trainer(small_options(dir), c).resume(dir),
                      Catch::Contains("other hyperparameters") && Catch::Contains("entropy_coef"));
  }
  SECTION("another seed") {
    CHECK_THROWS_WITH(goals_trainer(small_options(dir, 9)).resume(dir), Catch::Contains("seed 1"));
  }
  SECTION("other evaluation options") {
    auto o = small_options(dir);
    o.eval_episodes = 4;
    CHECK_THROWS_WITH(goals_trainer(o).resume(dir),
                      Catch::Contains("other training options (/eval_episodes: 3 before, 4 now)"));
  }
  SECTION("another description of the environments") {
    auto trainer = goals_trainer(small_options(dir));
    trainer.describe_environment({{"mask", "oracle"}});
    CHECK_THROWS_WITH(trainer.resume(dir),
                      Catch::Contains("other environment settings (the value: null before") && Catch::Contains("oracle"));
  }
  SECTION("another number of environments") {
    auto c = small_config();
    c.num_envs = 3;
    CHECK_THROWS_WITH(goals_trainer(small_options(dir), c).resume(dir), Catch::Contains("4 training environments"));
  }
  SECTION("environments of the same sizes but other dynamics") {
    tasks::Goals shorter;
    shorter.horizon = 1;  // the current episodes cannot be replayed
    CHECK_THROWS_WITH(goals_trainer(small_options(dir), small_config(), shorter).resume(dir),
                      Catch::Contains("training environments"));
  }
  SECTION("another algorithm") {
    CHECK_THROWS_WITH((goals_trainer<tasks::Goals, decpomdp::IPPO>(small_options(dir)).resume(dir)),
                      Catch::Contains("not ippo"));
  }
  SECTION("no checkpoint at all") {
    const fs::path empty = fresh_dir("empty");
    fs::create_directories(empty);
    CHECK_THROWS_WITH(goals_trainer(small_options(empty)).resume(empty), Catch::Contains("no checkpoints"));
    fs::remove_all(empty);
  }
  // The damaged file was not replaced by anything: training never loses what it wrote.
  CHECK(fs::exists(file));
  fs::remove_all(dir);
}

TEST_CASE("A fresh run refuses to overwrite an existing run unless asked", "[train]") {
  const fs::path dir = fresh_dir("existing");
  goals_trainer(small_options(dir)).run(Budget{512});
  CHECK_THROWS_WITH(goals_trainer(small_options(dir)).run(Budget{512}), Catch::Contains("already holds a training run"));
  auto o = small_options(dir);
  o.overwrite = true;
  CHECK(goals_trainer(o).run(Budget{512}).status == "completed");
  fs::remove_all(dir);
}

TEST_CASE("Only the newest checkpoints are kept", "[train]") {
  const fs::path dir = fresh_dir("keep");
  auto o = small_options(dir);
  o.keep_checkpoints = 2;
  goals_trainer(o).run(Budget{full});
  const auto kept = train::list_checkpoints(dir);
  REQUIRE(kept.size() == 2);
  CHECK(kept[0].first == 6);
  CHECK(kept[1].first == 8);
  CHECK(train::latest_checkpoint(dir) == train::checkpoint_path(dir, 8));
  fs::remove_all(dir);
}

TEST_CASE("The run folder holds config.json and summary.json", "[train]") {
  const fs::path dir = fresh_dir("files");
  const train::Summary s = goals_trainer(small_options(dir)).run(Budget{1024});
  const auto config = nlohmann::json::parse(read_text(dir / "config.json"));
  CHECK(config["algorithm"] == "mappo");
  CHECK(config["config"]["batch_size"] == 256);
  CHECK(config["options"]["eval_interval"] == 2);
  CHECK(config["metrics"] == nlohmann::json::array({"success"}));
  const auto summary = nlohmann::json::parse(read_text(dir / "summary.json"));
  CHECK(summary["status"] == "completed");
  CHECK(summary["timesteps"] == 1024);
  CHECK(summary["evaluation"]["iteration"] == 4);
  CHECK(summary["evaluation"]["greedy"]["episodes"] == 6);
  CHECK(summary["evaluation"]["greedy"].contains("mean_success"));
  CHECK(summary["best_evaluation"]["greedy"]["mean_return"].get<double>() >=
        summary["evaluation"]["greedy"]["mean_return"].get<double>());
  CHECK(s.policy == dir / "policy.ckpt");
  fs::remove_all(dir);
}

TEST_CASE("A program's sections of config.json are there from the start, its summary fields at the end", "[train]") {
  const fs::path dir = fresh_dir("sections");
  auto trainer = goals_trainer(small_options(dir));
  trainer.describe_run("world", {{"size", 13}});
  CHECK_THROWS_AS(trainer.describe_run("config", 1), std::invalid_argument);  // the trainer's own
  trainer.summarise_with([](const train::Summary& s, nlohmann::json& j) { j["steps_seen"] = s.timesteps; });
  std::size_t iterations = 0;
  nlohmann::json during;
  trainer.run(Budget{512}, {.on_iteration = [&](const auto&, const auto*) {
                if (iterations++ == 0) during = nlohmann::json::parse(read_text(dir / "config.json"));
              }});
  CHECK(during["world"]["size"] == 13);  // written with the trainer's fields, before any iteration ended
  CHECK(during["config"]["batch_size"] == 256);
  const auto summary = nlohmann::json::parse(read_text(dir / "summary.json"));
  CHECK(summary["steps_seen"] == 512);
  CHECK(summary["status"] == "completed");
  fs::remove_all(dir);
}

TEST_CASE("Evaluation is deterministic and matches train::evaluate", "[train]") {
  auto trainer = goals_trainer(small_options(""));
  trainer.run(Budget{512});
  const train::EvaluationResult a = trainer.evaluate(), b = trainer.evaluate();
  CHECK(a.greedy.mean_return == b.greedy.mean_return);
  CHECK(a.sampled.mean_return == b.sampled.mean_return);
  CHECK(a.sampled.mean_length == b.sampled.mean_length);
  const auto greedy = train::evaluate(trainer.policy(), std::vector<tasks::Goals>(2), 3, true, 0, 2);
  CHECK(greedy.mean_return == a.greedy.mean_return);
  CHECK(greedy.episodes == 6);
}

TEST_CASE("A composed, masked environment trains through the Trainer", "[train]") {
  auto c = small_config();
  train::Trainer<ring::RingEnv, decpomdp::IPPO> trainer(std::vector<ring::RingEnv>(4, ring::make_env(3)),
                                                         std::vector<ring::RingEnv>(1, ring::make_env(3)), c,
                                                         small_options(""));
  const train::Summary s = trainer.run(Budget{1024});
  CHECK(s.iterations == 4);
  CHECK(s.evaluation->greedy.episodes == 3);
}

TEST_CASE("The Trainer checks its environments", "[train]") {
  auto c = small_config();
  CHECK_THROWS_WITH((train::Trainer<tasks::Goals, decpomdp::MAPPO>(std::vector<tasks::Goals>(3), {}, c, small_options(""))),
                    Catch::Contains("config.num_envs is 4 but 3"));
  tasks::Goals longer;
  longer.length = 9;
  CHECK_THROWS_WITH((train::Trainer<tasks::Goals, decpomdp::MAPPO>(std::vector<tasks::Goals>(4), {longer}, c,
                                                                   small_options(""))),
                    Catch::Contains("evaluation environments"));
  const std::vector<tasks::Goals> two{tasks::Goals{}, longer};
  CHECK(train::replicate(two, 5).size() == 5);
  CHECK(train::replicate(two, 5)[3].length == 9);
}

TEST_CASE("The best evaluation follows the given order and policy-best.ckpt holds its policy", "[train]") {
  const fs::path dir = fresh_dir("best");
  auto trainer = goals_trainer(small_options(dir));
  // The lowest greedy return: an order the default would never pick.
  trainer.rank_evaluations_by([](const train::EvaluationResult& e, const train::EvaluationResult& best) {
    return e.greedy.mean_return < best.greedy.mean_return;
  });
  std::vector<std::pair<double, std::string>> evaluations;  // (greedy return, policy file) per evaluation
  train::TrainerCallbacks callbacks;
  callbacks.on_iteration = [&](const decpomdp::ppo::IterationReport& r, const train::EvaluationResult* e) {
    if (e == nullptr) return;
    const fs::path file = dir / ("policy-at-" + std::to_string(r.iteration) + ".ckpt");
    trainer.policy().save(file);
    evaluations.emplace_back(e->greedy.mean_return, read_text(file));
  };
  const train::Summary s = trainer.run(Budget{full}, callbacks);
  REQUIRE(evaluations.size() == 4);
  // The first of the lowest: a tie does not replace the best.
  const auto lowest = std::min_element(evaluations.begin(), evaluations.end(),
                                       [](const auto& a, const auto& b) { return a.first < b.first; });
  REQUIRE(s.best);
  CHECK(s.best->greedy.mean_return == lowest->first);
  CHECK(s.best_iteration == 2 * static_cast<std::uint64_t>(lowest - evaluations.begin() + 1));
  CHECK(read_text(dir / "policy-best.ckpt") == lowest->second);
  fs::remove_all(dir);
}

TEST_CASE("A run of no iterations evaluates its starting policy once", "[train]") {
  const fs::path dir = fresh_dir("no_iterations");
  auto trainer = goals_trainer(small_options(dir));
  const train::Summary s = trainer.run(Budget{0});
  REQUIRE(s.evaluation);
  CHECK(s.evaluation_iteration == 0);
  CHECK(s.evaluation->greedy.episodes == 6);
  REQUIRE(s.best);
  CHECK(fs::exists(dir / "policy-best.ckpt"));
  // An evaluation recorded before run() is the one of iteration 0: run() does not repeat it.
  const fs::path again = fresh_dir("recorded");
  auto recorded = goals_trainer(small_options(again));
  const train::EvaluationResult e = recorded.record_evaluation();
  CHECK(fs::exists(again / "policy-best.ckpt"));
  const train::Summary r = recorded.run(Budget{0});
  REQUIRE(r.evaluation);
  CHECK(r.evaluation->greedy.mean_return == e.greedy.mean_return);
  CHECK(r.evaluation->greedy.mean_return == s.evaluation->greedy.mean_return);
  fs::remove_all(dir);
  fs::remove_all(again);
}
