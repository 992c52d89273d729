// Proof that the learners learn, with fixed seeds and test-sized budgets.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/mappo.hpp>

#include "tasks.hpp"

namespace ppo = decpomdp::ppo;
namespace train = decpomdp::train;
using decpomdp::Budget;

namespace {

ppo::Config learning_config() {
  ppo::Config c;
  c.num_envs = 8;
  c.batch_size = 1024;
  c.minibatch_size = 512;
  c.epochs = 5;
  c.actor_learning_rate = 1e-3;
  c.critic_learning_rate = 1e-3;
  return c;
}

train::Options quiet(std::uint64_t seed) {
  train::Options o;
  o.seed = seed;
  o.threads = 2;
  o.output_dir = "";  // nothing written
  o.progress = train::ProgressMode::none;
  o.eval_interval = 0;
  o.eval_episodes = 25;
  return o;
}

// Trains on Goals, then checks every greedy evaluation episode against its optimum.
template <class Algo>
void reaches_the_optimum_on_goals() {
  const std::vector<tasks::Goals> envs(8), evals(4);
  train::Trainer<tasks::Goals, Algo> trainer(envs, evals, learning_config(), quiet(1));
  trainer.run(Budget{60000});
  // The evaluation environments' episode seeds are public, so the optimum of each
  // evaluation episode can be computed independently of the learner.
  train::Evaluator<tasks::Goals> evaluator(evals, 0, 25, 1000);
  decpomdp::ThreadPool pool{2};
  const ppo::EpisodeStats greedy = evaluator.run(trainer.learner().actors(), true, pool);
  REQUIRE(greedy.episodes == 100);
  double optimum = 0.0;
  for (std::size_t j = 0; j < 4; ++j) {
    for (std::size_t k = 0; k < 25; ++k) {
      tasks::Goals probe;
      std::vector<float> obs(probe.num_agents() * probe.observation_size());
      probe.reset(evaluator.episode_seed(j, k), obs);
      INFO("evaluation environment " << j << ", episode " << k);
      CHECK(evaluator.record(j, k).total_return == probe.optimal_total_return());
      optimum += probe.optimal_total_return() / 100.0;
    }
  }
  CHECK(greedy.mean_return == Approx(optimum));
  CHECK(greedy.metrics[0].name == "success");
  CHECK(greedy.metrics[0].value == 1.0);
}

double sampled_correct(const auto& trainer_stats) { return trainer_stats.sampled.metrics[0].value; }

}  // namespace

TEST_CASE("MAPPO reaches the optimum of the Goals task", "[learning][slow]") {
  reaches_the_optimum_on_goals<decpomdp::MAPPO>();
}

TEST_CASE("IPPO reaches the optimum of the Goals task", "[learning][slow]") {
  reaches_the_optimum_on_goals<decpomdp::IPPO>();
}

TEST_CASE("The centralised critic learns faster when others' situation drives the team reward", "[learning][slow]") {
  // CueBonus: a large reward term depends on the other agents' cues. MAPPO's critic sees
  // them in the global state and removes that term from the advantage; IPPO's local critic
  // cannot, so its policy gradient is noisier. After the same 10240 steps (seeds 1-6 all
  // give MAPPO about 0.97 and IPPO about 0.75 correct when sampling from the policy):
  const std::vector<tasks::CueBonus> envs(8), evals(4);
  train::Options o = quiet(1);
  o.eval_episodes = 250;
  train::Trainer<tasks::CueBonus, decpomdp::MAPPO> mappo(envs, evals, learning_config(), o);
  train::Trainer<tasks::CueBonus, decpomdp::IPPO> ippo(envs, evals, learning_config(), o);
  const train::Summary m = mappo.run(Budget{10240});
  const train::Summary i = ippo.run(Budget{10240});
  REQUIRE(m.evaluation.has_value());
  REQUIRE(i.evaluation.has_value());
  const double mappo_correct = sampled_correct(*m.evaluation);
  const double ippo_correct = sampled_correct(*i.evaluation);
  INFO("MAPPO " << mappo_correct << ", IPPO " << ippo_correct);
  CHECK(mappo_correct > 0.93);
  CHECK(ippo_correct < 0.87);
  CHECK(mappo_correct - ippo_correct > 0.1);
}

TEST_CASE("Masked agents with different action counts learn their best allowed action", "[learning][slow]") {
  tasks::Picky env;
  env.agents = 3;
  decpomdp::MAPPO algo(env, learning_config(), 3, 2);
  std::vector<double> returns;
  ppo::Callbacks callbacks;
  callbacks.on_iteration = [&](const ppo::IterationReport& r) { returns.push_back(r.training.mean_return); };
  algo.train(env, Budget{40960}, callbacks);
  // Random allowed actions are right well under half the time; the optimum is 10 steps x 3 agents.
  CHECK(returns.front() < 15.0);
  CHECK(returns.back() > 29.0);
}

TEST_CASE("A recurrent actor remembers what a feed-forward one cannot", "[learning][slow][recurrent]") {
  // Recall: the cue is seen at the first step only and must be answered three steps later.
  // Without memory the greedy answer is right one time in three; with a GRU it is learned.
  for (const auto algo : {"mappo", "ippo"}) {
    const std::vector<tasks::Recall> envs(8), evals(4);
    ppo::Config c = learning_config();
    train::Options o = quiet(2);
    o.eval_episodes = 50;
    auto correct = [&](std::size_t recurrent) {
      c.recurrent = recurrent;
      c.recurrent_chunk = 4;  // one episode
      return decpomdp::with_algorithm(algo, [&]<class A>(std::type_identity<A>) {
        train::Trainer<tasks::Recall, A> trainer(envs, evals, c, o);
        const train::Summary s = trainer.run(Budget{40960});
        REQUIRE(s.evaluation.has_value());
        return s.evaluation->greedy.metrics[0].value;
      });
    };
    const double feed_forward = correct(0), recurrent = correct(16);
    INFO(algo << ": feed-forward " << feed_forward << ", recurrent " << recurrent);
    CHECK(feed_forward < 0.6);
    CHECK(recurrent > 0.95);
  }
}

TEST_CASE("A recurrent critic predicts returns that the current observation does not tell", "[learning][slow][recurrent]") {
  // Payout: the reward at the fourth step is the cue seen at the first. IPPO's local critic
  // sees the agent's observation only: without memory it explains the returns of the first
  // step and not of the three after it.
  auto explained = [](std::size_t critic_recurrent) {
    ppo::Config c = learning_config();
    c.critic_recurrent = critic_recurrent;
    c.recurrent_chunk = 4;
    tasks::Payout env;
    decpomdp::IPPO algo(env, c, 4, 2);
    double last = 0.0;
    ppo::Callbacks callbacks;
    callbacks.on_iteration = [&](const ppo::IterationReport& r) { last = r.update.explained_variance; };
    algo.train(env, Budget{20480}, callbacks);
    return last;
  };
  const double feed_forward = explained(0), recurrent = explained(16);
  INFO("explained variance: feed-forward critic " << feed_forward << ", recurrent critic " << recurrent);
  CHECK(feed_forward < 0.6);
  CHECK(recurrent > 0.9);
}
