// A run spread over processes (here threads playing them, thread_team.hpp) is the same,
// byte for byte, as one process's with the same seed and num_envs, for any split.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/ippo.hpp>
#include <decpomdp/mappo.hpp>

#include "common.hpp"
#include "tasks.hpp"
#include "thread_team.hpp"

using namespace testing;
using decpomdp::Budget;
using decpomdp::distributed::Group;
namespace train = decpomdp::train;

namespace {

// What a VectorEnv shows after each step, recorded for comparison.
struct Trace {
  std::vector<float> observations, states, rewards;
  std::vector<int> done;
  std::vector<double> record_returns;
  std::vector<std::string> metric_names;
  std::vector<double> metric_values;
  std::vector<std::vector<int>> snapshot_actions;
  bool operator==(const Trace&) const = default;
};

void record(const decpomdp::VectorEnv<tasks::Goals>& envs, Trace& t) {
  t.observations.insert(t.observations.end(), envs.observations().begin(), envs.observations().end());
  t.states.insert(t.states.end(), envs.states().begin(), envs.states().end());
  t.rewards.insert(t.rewards.end(), envs.rewards().begin(), envs.rewards().end());
  for (std::size_t e = 0; e < envs.num_envs(); ++e) {
    if (!envs.outcomes()[e].done()) continue;
    const decpomdp::EpisodeRecord& r = envs.episode(e);
    t.done.push_back(static_cast<int>(e));
    t.record_returns.push_back(r.total_return);
    for (std::size_t m = 0; m < r.metric_count; ++m) {
      t.metric_names.emplace_back(r.metrics[m].name);
      t.metric_values.push_back(r.metrics[m].value);
    }
  }
}

// Steps 5 Goals copies with the same random actions, restores the snapshot of step 30 in
// a second VectorEnv and steps both on; in @p group.
Trace play(Group& group, std::size_t threads) {
  decpomdp::ThreadPool pool(threads);
  const auto make = [&] {
    decpomdp::VectorEnv<tasks::Goals> v(std::vector<tasks::Goals>(5), decpomdp::SeedTree{9}, pool);
    v.spread_over(group);
    return v;
  };
  decpomdp::VectorEnv<tasks::Goals> envs = make();
  envs.reset();
  Trace t;
  decpomdp::Rng rng(4);
  std::vector<int> actions(envs.num_envs() * envs.num_agents());
  const auto step = [&](decpomdp::VectorEnv<tasks::Goals>& v) {
    for (int& a : actions) a = static_cast<int>(rng.uniform_int(3));
    v.step(actions);
    record(v, t);
  };
  for (int s = 0; s < 30; ++s) step(envs);
  const decpomdp::VectorEnvSnapshot snap = envs.snapshot();
  t.snapshot_actions = snap.actions;
  decpomdp::VectorEnv<tasks::Goals> restored = make();
  restored.restore(snap);
  record(restored, t);
  for (int s = 0; s < 30; ++s) step(restored);
  // Each process stepped only its block: the others' copies were never even reset here.
  const decpomdp::distributed::Block mine = group.block(envs.num_envs());
  for (std::size_t e = 0; e < envs.num_envs(); ++e) {
    CHECK(restored.env(e).cell.empty() == !mine.contains(e));
  }
  return t;
}

template <class Work>
std::vector<decltype(std::declval<Work>()(std::declval<Group&>()))> on_team(std::size_t size, Work work) {
  std::vector<decltype(work(std::declval<Group&>()))> out(size);
  ThreadTeam(size).run([&](Group& g) { out[g.rank()] = work(g); });
  return out;
}

}  // namespace

TEST_CASE("A VectorEnv spread over processes steps, snapshots and restores as one process does", "[distributed]") {
  const Trace alone = play(decpomdp::distributed::solo(), 1);
  CHECK_FALSE(alone.done.empty());
  CHECK(alone.metric_names.front() == "success");
  for (std::size_t size : {2u, 3u, 7u}) {  // 7: more processes than environments
    const auto traces = on_team(size, [size](Group& g) { return play(g, size == 2 ? 2 : 1); });
    for (const Trace& t : traces) CHECK(t == alone);
  }
}

namespace {

struct Outcome {
  std::string progress, policy, best;
  std::vector<float> actor, critic;
  std::string error;
  bool operator==(const Outcome&) const = default;
};

template <class Algo>
Outcome outcome_of(const fs::path& dir, const train::Trainer<tasks::Goals, Algo>& t) {
  return {read_text(dir / "progress.csv"), read_text(dir / "policy.ckpt"), read_text(dir / "policy-best.ckpt"),
          std::vector<float>(t.learner().actors().net(0).parameters.begin(), t.learner().actors().net(0).parameters.end()),
          std::vector<float>(t.learner().critic(0).parameters.begin(), t.learner().critic(0).parameters.end()), ""};
}

// Trains in @p dir over @p group (rank 0 writes the files; every process returns its own
// networks), optionally stopping half-way and resuming.
template <class Algo = decpomdp::MAPPO>
Outcome train_in(Group& group, const fs::path& dir, std::size_t threads, const decpomdp::ppo::Config& config,
                 bool resume_half_way) {
  auto options = small_options(dir, 1, threads);
  auto make = [&] {
    auto t = goals_trainer<tasks::Goals, Algo>(options, config);
    t.spread_over(group);
    return t;
  };
  if (resume_half_way) {
    make().run(Budget{1024});
    (void)group.any(false);  // a barrier: rank 0 has written its files
  }
  auto trainer = make();
  if (resume_half_way) trainer.resume(dir);
  trainer.run(Budget{2048});
  return outcome_of(dir, trainer);
}

// A split: processes, threads each, and whether the run stops half-way and resumes.
struct Split {
  std::size_t processes = 2;
  std::size_t threads = 1;
  bool resume = false;
};

template <class Algo = decpomdp::MAPPO>
void check_splits(const std::string& name, const decpomdp::ppo::Config& config, const std::vector<Split>& splits) {
  const fs::path dir = fresh_dir("spread_" + name);
  const Outcome alone = train_in<Algo>(decpomdp::distributed::solo(), dir, 2, config, false);
  CHECK_FALSE(alone.policy.empty());
  for (const Split& split : splits) {
    fs::remove_all(dir);
    const auto outcomes = on_team(split.processes, [&](Group& g) {
      return train_in<Algo>(g, dir, split.threads, config, split.resume);
    });
    INFO(name << ": " << split.processes << " processes of " << split.threads << " threads"
              << (split.resume ? ", resumed half-way" : ""));
    CHECK(outcomes[0] == alone);
    for (std::size_t r = 1; r < split.processes; ++r) {
      CHECK(outcomes[r].actor == alone.actor);
      CHECK(outcomes[r].critic == alone.critic);
    }
  }
  fs::remove_all(dir);
}

}  // namespace

TEST_CASE("A training run spread over processes is the one-process run, byte for byte", "[distributed][train]") {
  // Each against one process of two threads.
  SECTION("MAPPO, the minibatch shards split") {
    check_splits("mappo", small_config(), {{2, 1, false}, {3, 2, true}});
  }
  SECTION("MAPPO, the inference chunks split too") {
    decpomdp::ppo::Config c = small_config();
    c.num_envs = 40;  // 80 columns a step: two inference chunks
    c.batch_size = 40 * 16;
    c.minibatch_size = 200;
    check_splits("mappo_wide", c, {{3, 1, false}});
  }
  SECTION("recurrent MAPPO") {
    decpomdp::ppo::Config c = small_config();
    c.recurrent = 8;
    c.critic_recurrent = 4;
    c.recurrent_chunk = 16;
    c.minibatch_size = 128;
    check_splits("recurrent", c, {{2, 1, true}});
  }
  SECTION("IPPO, one network per agent") {
    decpomdp::ppo::Config c = small_config();
    c.share_parameters = false;
    check_splits<decpomdp::IPPO>("ippo", c, {{3, 1, false}});
  }
}

namespace {

// Goals that counts the steps of the copies marked as training environments.
struct CountedGoals : tasks::Goals {
  bool counted = false;
  static std::atomic<std::uint64_t>& steps() {
    static std::atomic<std::uint64_t> n{0};
    return n;
  }
  decpomdp::StepOutcome step(std::span<const int> a, std::span<float> obs, std::span<float> r) {
    if (counted) ++steps();
    return tasks::Goals::step(a, obs, r);
  }
};

void counted_steps(Group& group, const fs::path& dir) {
  const decpomdp::ppo::Config c = small_config();
  CountedGoals trained;
  trained.counted = true;
  train::Trainer<CountedGoals, decpomdp::MAPPO> t(std::vector<CountedGoals>(c.num_envs, trained),
                                                  std::vector<CountedGoals>(2), c, small_options(dir));
  t.spread_over(group);
  t.run(Budget{1024});
}

}  // namespace

TEST_CASE("Spread, each process steps only its share of the training environments", "[distributed][train]") {
  const fs::path dir = fresh_dir("spread_counted");
  CountedGoals::steps() = 0;
  counted_steps(decpomdp::distributed::solo(), dir);
  const std::uint64_t alone = CountedGoals::steps().exchange(0);
  CHECK(alone == 1024);
  fs::remove_all(dir);
  ThreadTeam(3).run([&](Group& g) { counted_steps(g, dir); });
  CHECK(CountedGoals::steps() == alone);
  fs::remove_all(dir);
}

TEST_CASE("Spread, a signal mid-iteration stops every process after that iteration, and the run resumes",
          "[distributed][train]") {
  const fs::path dir = fresh_dir("spread_signal"), reference = fresh_dir("spread_signal_reference");
  goals_trainer(small_options(reference)).run(Budget{2048});
  std::vector<train::Summary> stopped(2);
  std::vector<std::string> progress(2);
  SignalGoals::sent() = false;
  ThreadTeam(2).run([&](Group& g) {
    SignalGoals signalling;
    signalling.countdown = 64 + 30;  // step 30 of the second iteration, in every process's copies
    auto first = goals_trainer<SignalGoals>(small_options(dir), small_config(), signalling);
    first.spread_over(g);
    stopped[g.rank()] = first.run(Budget{2048});
    (void)g.any(false);  // a barrier: both runs (and their interrupt guards) have ended
    auto resumed = goals_trainer<SignalGoals>(small_options(dir));  // countdown off
    resumed.spread_over(g);
    resumed.resume(dir);
    resumed.run(Budget{2048});
  });
  for (const train::Summary& s : stopped) {
    CHECK(s.status == "interrupted");
    CHECK(s.iterations == 2);  // the iteration in progress was finished, not dropped
  }
  CHECK(fs::exists(train::checkpoint_path(dir, 2)));
  CHECK(read_text(dir / "progress.csv") == read_text(reference / "progress.csv"));
  CHECK(read_text(dir / "policy.ckpt") == read_text(reference / "policy.ckpt"));
  fs::remove_all(dir);
  fs::remove_all(reference);
}

TEST_CASE("A refusal on one process ends the spread run on every process", "[distributed][train]") {
  const fs::path dir = fresh_dir("spread_refusal");
  goals_trainer(small_options(dir)).run(Budget{256});  // the folder now holds a run
  auto options = small_options(dir);
  std::vector<std::string> errors(2);
  ThreadTeam(2).run([&](Group& g) {
    auto t = goals_trainer(options);
    t.spread_over(g);
    try {
      t.run(Budget{512});
    } catch (const std::runtime_error& e) {
      errors[g.rank()] = e.what();
    }
  });
  CHECK_THAT(errors[0], Catch::Contains("already holds a training run"));
  CHECK_THAT(errors[1], Catch::Contains("another process of the run failed"));
  fs::remove_all(dir);
}
