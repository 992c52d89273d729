#include <catch2/catch.hpp>

#include <decpomdp/mappo.hpp>
#include <filesystem>
#include <vector>

#include "ring.hpp"
#include "tasks.hpp"

namespace ppo = decpomdp::ppo;
using decpomdp::Budget;
using decpomdp::IPPO;
using decpomdp::MAPPO;

static_assert(decpomdp::Algorithm<MAPPO, tasks::Goals>);
static_assert(decpomdp::Algorithm<IPPO, tasks::Picky>);
static_assert(decpomdp::Algorithm<MAPPO, ring::RingEnv>);
static_assert(decpomdp::explain_algorithm<IPPO, ring::RingEnv>());

namespace {

ppo::Config small() {
  ppo::Config c;
  c.num_envs = 4;
  c.batch_size = 256;
  c.minibatch_size = 100;  // not a multiple of the shard size: partial shards and minibatches
  c.epochs = 2;
  c.hidden_sizes = {32, 32};
  return c;
}

template <class Algo, class Env>
Algo trained(Env env, const ppo::Config& c, std::uint64_t seed, std::size_t threads, std::uint64_t budget) {
  Algo algo(env, c, seed, threads);
  ppo::Callbacks none;
  algo.train(env, Budget{budget}, none);
  return algo;
}

bool same_networks(const auto& a, const auto& b) {
  for (std::size_t g = 0; g < a.groups(); ++g) {
    if (a.actors().net(g).parameters != b.actors().net(g).parameters) return false;
    if (a.critic(g).parameters != b.critic(g).parameters) return false;
  }
  return true;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".ckpt");
}

}  // namespace

TEST_CASE("Training is a function of the seed, for any thread count", "[ppo]") {
  const auto a = trained<MAPPO>(tasks::Goals{}, small(), 5, 1, 1024);
  const auto b = trained<MAPPO>(tasks::Goals{}, small(), 5, 1, 1024);
  const auto c = trained<MAPPO>(tasks::Goals{}, small(), 5, 2, 1024);
  const auto d = trained<MAPPO>(tasks::Goals{}, small(), 6, 1, 1024);
  CHECK(a.iterations() == 4);
  CHECK(a.timesteps() == 1024);
  CHECK(same_networks(a, b));
  CHECK(same_networks(a, c));
  CHECK_FALSE(same_networks(a, d));
}

TEST_CASE("Training changes the networks and reports sensible statistics", "[ppo]") {
  tasks::Goals env;
  MAPPO algo(env, small(), 1);
  const MAPPO before = algo;
  ppo::Callbacks callbacks;
  std::vector<ppo::IterationReport> reports;
  callbacks.on_iteration = [&](const ppo::IterationReport& r) { reports.push_back(r); };
  algo.train(env, Budget{512}, callbacks);
  REQUIRE(reports.size() == 2);
  CHECK(reports[1].iteration == 2);
  CHECK(reports[1].timesteps == 512);
  const ppo::UpdateStats& u = reports[0].update;
  CHECK(u.epochs == 2);
  // 256 steps x 2 agents = 512 samples in minibatches of 100: 6 steps per epoch.
  CHECK(u.gradient_steps == 12);
  CHECK(u.entropy > 0.9);  // near log 3 for a fresh policy
  CHECK(u.entropy < std::log(3.0) + 1e-6);
  CHECK(u.approx_kl >= 0.0);
  CHECK(reports[0].training.episodes > 0);
  CHECK_FALSE(same_networks(algo, before));
}

TEST_CASE("Stopping callbacks end training between iterations", "[ppo]") {
  tasks::Goals env;
  MAPPO algo(env, small(), 1);
  ppo::Callbacks callbacks;
  callbacks.should_stop = [&] { return algo.iterations() >= 3; };
  algo.train(env, Budget{100000}, callbacks);
  CHECK(algo.iterations() == 3);
}

TEST_CASE("Masked agents with different action counts train without an invalid action", "[ppo]") {
  // Picky throws on any masked or missing action.
  for (bool share : {true, false}) {
    ppo::Config c = small();
    c.share_parameters = share;
    tasks::Picky env;
    env.agents = 3;
    IPPO algo(env, c, 2);
    ppo::Callbacks none;
    CHECK_NOTHROW(algo.train(env, Budget{2048}, none));
    CHECK(algo.groups() == (share ? 1U : 3U));
    if (!share) CHECK(algo.actors().net(0).parameters != algo.actors().net(1).parameters);
  }
}

TEST_CASE("Parameter sharing off gives every agent its own networks", "[ppo]") {
  ppo::Config c = small();
  c.share_parameters = false;
  auto algo = trained<MAPPO>(ring::make_env(3), c, 4, 1, 512);
  CHECK(algo.groups() == 3);
  CHECK(algo.critic(0).parameters != algo.critic(2).parameters);
  CHECK(algo.actors().net(1).parameters != algo.actors().net(2).parameters);
}

TEST_CASE("A saved learner continues exactly like the original", "[ppo]") {
  tasks::Goals env;
  auto original = trained<IPPO>(env, small(), 9, 1, 512);
  const auto file = temp_file("ppo_save");
  original.save(file);
  IPPO restored(env, small(), 9);
  restored.load(file);
  CHECK(same_networks(original, restored));
  CHECK(restored.iterations() == original.iterations());
  ppo::Callbacks none;
  original.train(env, Budget{1024}, none);
  restored.train(env, Budget{1024}, none);
  CHECK(same_networks(original, restored));
  std::filesystem::remove(file);
}

TEST_CASE("Loading a state written for something else is a clear error", "[ppo]") {
  tasks::Goals env;
  const auto file = temp_file("ppo_mismatch");
  trained<MAPPO>(env, small(), 3, 1, 256).save(file);
  ppo::Config other = small();
  other.epochs = 3;
  MAPPO different_config(env, other, 3);
  CHECK_THROWS_WITH(different_config.load(file), Catch::Contains("other hyperparameters") && Catch::Contains("epochs: 2 vs 3"));
  MAPPO different_seed(env, small(), 4);
  CHECK_THROWS_WITH(different_seed.load(file), Catch::Contains("seed 3") && Catch::Contains("seed 4"));
  IPPO different_algorithm(env, small(), 3);
  CHECK_THROWS_WITH(different_algorithm.load(file), Catch::Contains("written by mappo, not ippo"));
  tasks::Goals longer;
  longer.length = 9;
  MAPPO different_spaces(longer, small(), 3);
  CHECK_THROWS_WITH(different_spaces.load(file), Catch::Contains("spaces"));
  std::filesystem::remove(file);
}

TEST_CASE("A learner state is read all or nothing", "[ppo]") {
  tasks::Goals env;
  const auto learned = trained<MAPPO>(env, small(), 3, 1, 512);
  decpomdp::nn::Archive archive("damaged");
  learned.write_state(archive);
  // Read after the networks, moments and generators (the last section of a feed-forward learner).
  archive.put<std::uint64_t>("counters", std::vector<std::uint64_t>{1, 2});
  MAPPO learner(env, small(), 3);
  const MAPPO untouched(env, small(), 3);
  CHECK_THROWS_WITH(learner.read_state(archive), Catch::Contains("section 'counters' holds 2 values, expected 3"));
  CHECK(learner.iterations() == 0);
  CHECK(same_networks(learner, untouched));
  CHECK_FALSE(same_networks(learner, learned));
}

TEST_CASE("A VectorEnv that does not match the config is rejected", "[ppo]") {
  decpomdp::ThreadPool pool{1};
  MAPPO algo(tasks::Goals{}, small(), 1);
  decpomdp::VectorEnv<tasks::Goals> three(std::vector<tasks::Goals>(3), decpomdp::SeedTree{1}, pool);
  three.reset();
  CHECK_THROWS_WITH(algo.iterate(three, pool, {}), Catch::Contains("config.num_envs = 4"));
}

TEST_CASE("During the actor warm-up only the critic learns", "[ppo]") {
  ppo::Config c = small();
  c.actor_warmup = 2;
  tasks::Goals env;
  MAPPO algo(env, c, 3);
  const MAPPO before = algo;
  ppo::Callbacks none;
  algo.train(env, Budget{512}, none);  // two iterations
  CHECK(algo.actors().net(0).parameters == before.actors().net(0).parameters);
  CHECK(algo.critic(0).parameters != before.critic(0).parameters);
  algo.train(env, Budget{768}, none);  // the third
  CHECK(algo.actors().net(0).parameters != before.actors().net(0).parameters);
}

TEST_CASE("Decaying step sizes change the updates after the first iteration and stop them at zero", "[ppo]") {
  ppo::Config decaying = small();
  decaying.learning_rate_decay_steps = 512;  // factors 1, 0.5 and then 0 for iterations of 256 steps
  tasks::Goals env;
  MAPPO algo(env, decaying, 3);
  MAPPO constant(env, small(), 3);
  ppo::Callbacks none;
  algo.train(env, Budget{256}, none);
  constant.train(env, Budget{256}, none);
  CHECK(algo.actors().net(0).parameters == constant.actors().net(0).parameters);
  algo.train(env, Budget{512}, none);
  constant.train(env, Budget{512}, none);
  CHECK(algo.actors().net(0).parameters != constant.actors().net(0).parameters);
  CHECK(algo.critic(0).parameters != constant.critic(0).parameters);
  const MAPPO decayed = algo;
  algo.train(env, Budget{768}, none);
  CHECK(algo.timesteps() == 768);
  CHECK(algo.actors().net(0).parameters == decayed.actors().net(0).parameters);
  CHECK(algo.critic(0).parameters == decayed.critic(0).parameters);
}

TEST_CASE("set_actors takes another learner's policy of the same shape only", "[ppo]") {
  tasks::Goals env;
  MAPPO a(env, small(), 1);
  const MAPPO b(env, small(), 2);
  REQUIRE(a.actors().net(0).parameters != b.actors().net(0).parameters);
  a.set_actors(b.actors());
  CHECK(a.actors().net(0).parameters == b.actors().net(0).parameters);
  CHECK(a.critic(0).parameters != b.critic(0).parameters);  // the critic is its own
  ppo::Config narrow = small();
  narrow.hidden_sizes = {8};
  const MAPPO c(env, narrow, 1);
  CHECK_THROWS_AS(a.set_actors(c.actors()), std::invalid_argument);
}

TEST_CASE("Recurrent training is a function of the seed, for any thread count", "[ppo][recurrent]") {
  ppo::Config c = small();
  c.recurrent = 8;
  c.recurrent_chunk = 8;
  c.minibatch_size = 96;  // 12 sequences: one full shard of 8 and a partial one
  const auto a = trained<MAPPO>(tasks::Recall{}, c, 5, 1, 1024);
  const auto b = trained<MAPPO>(tasks::Recall{}, c, 5, 2, 1024);
  const auto d = trained<MAPPO>(tasks::Recall{}, c, 6, 1, 1024);
  CHECK(a.actors().recurrent() == 8);
  CHECK(same_networks(a, b));
  CHECK_FALSE(same_networks(a, d));
  c.recurrent_chunk = 4;  // the sequence length changes the gradients
  CHECK_FALSE(same_networks(a, trained<MAPPO>(tasks::Recall{}, c, 5, 1, 1024)));
  // A recurrent critic too, alone and with a recurrent actor (IPPO's local critic).
  for (std::size_t actor : {0, 8}) {
    c.recurrent = actor;
    c.critic_recurrent = 8;
    const auto e = trained<IPPO>(tasks::Recall{}, c, 5, 1, 1024);
    CHECK(e.critic(0).spec.recurrent == 8);
    CHECK(same_networks(e, trained<IPPO>(tasks::Recall{}, c, 5, 2, 1024)));
  }
}

TEST_CASE("One learner trains teams of several sizes, each team as a learner of its size alone would",
          "[ppo][teams][recurrent]") {
  ppo::Config c = small();
  c.recurrent = 8;
  c.critic_recurrent = 4;
  c.recurrent_chunk = 8;
  c.minibatch_size = 96;
  tasks::Goals three, two;
  three.agents = 3;
  two.agents = 2;
  decpomdp::ThreadPool pool(1);
  const auto vector_env = [&](const tasks::Goals& env, std::uint64_t seed) {
    decpomdp::VectorEnv<tasks::Goals> v(std::vector<tasks::Goals>(c.num_envs, env), decpomdp::SeedTree{seed}, pool,
                                        IPPO::vector_env_options(false));
    v.reset();
    return v;
  };
  IPPO mixed(three, c, 7);
  REQUIRE(mixed.add_team(ppo::spaces_of(two)) == 1);
  IPPO alone(two, c, 7);  // the same networks and generators: one shared network without agent ids
  auto mixed_pairs = vector_env(two, 3), alone_pairs = vector_env(two, 3);
  for (int i = 0; i < 2; ++i) {
    REQUIRE(mixed.iterate(mixed_pairs, pool, {}, 1));
    REQUIRE(alone.iterate(alone_pairs, pool, {}));
  }
  CHECK(same_networks(mixed, alone));  // the team's recurrent states were its own between its iterations
  CHECK(mixed.actors().spaces().agents == 3);
  CHECK(mixed.timesteps() == alone.timesteps());

  // An iteration of the pairs leaves the own team's recurrent states as they were.
  auto triples = vector_env(three, 4);
  REQUIRE(mixed.iterate(triples, pool, {}));
  decpomdp::nn::Archive before("before"), after("after");
  mixed.write_state(before);
  REQUIRE(mixed.iterate(mixed_pairs, pool, {}, 1));
  mixed.write_state(after);
  CHECK(before.get<float>("memory/actor") == after.get<float>("memory/actor"));
  CHECK(before.get<float>("memory/critic") == after.get<float>("memory/critic"));
  CHECK(before.get<float>("team/1/memory/actor") != after.get<float>("team/1/memory/actor"));

  // The checkpoint holds both teams: a learner of the same teams continues alike; one of
  // other teams refuses it.
  const auto file = temp_file("teams");
  mixed.save(file);
  IPPO restored(three, c, 7);
  restored.add_team(ppo::spaces_of(two));
  restored.load(file);
  auto restored_pairs = mixed_pairs;
  REQUIRE(restored.iterate(restored_pairs, pool, {}, 1));
  REQUIRE(mixed.iterate(mixed_pairs, pool, {}, 1));
  CHECK(same_networks(mixed, restored));
  IPPO one_team(three, c, 7);
  CHECK_THROWS_WITH(one_team.load(file), Catch::Contains("teams [2] besides its own, this one has []"));
  std::filesystem::remove(file);
  CHECK_THROWS_WITH(mixed.iterate(triples, pool, {}, 2), Catch::Contains("team 2 was not added"));
}

TEST_CASE("Only learners whose networks take any team add teams", "[ppo][teams]") {
  tasks::Goals three, two;
  three.agents = 3;
  two.agents = 2;
  MAPPO mappo(three, small(), 1);  // its shared critic sees the agent's one-hot identity
  CHECK_THROWS_WITH(mappo.add_team(ppo::spaces_of(two)),
                    Catch::Contains("this critic cannot take teams of several sizes"));
  ppo::Config with_ids = small();
  with_ids.agent_id = true;
  IPPO ids(three, with_ids, 1);
  CHECK_THROWS_WITH(ids.add_team(ppo::spaces_of(two)), Catch::Contains("share one network without agent ids"));
  IPPO ippo(three, small(), 1);
  CHECK_THROWS_WITH(ippo.add_team(ppo::spaces_of(tasks::Picky{})), Catch::Contains("observations or actions differ"));
  CHECK(ippo.add_team(ppo::spaces_of(two)) == 1);
  CHECK(ippo.added_teams() == 1);
}
