// VDN and QMIX as Algorithms: they plug into the Trainer, resume exactly (replay buffer,
// unfinished episodes and exploration included), give the same run for any thread count,
// explore only allowed actions and refuse a foreign checkpoint.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <decpomdp/algorithms.hpp>
#include <decpomdp/mappo.hpp>
#include <decpomdp/model.hpp>

#include "helpers.hpp"

namespace {

namespace fs = std::filesystem;
namespace dm = decpomdp::model;
namespace train = decpomdp::train;
using decpomdp::QMIX;
using decpomdp::VDN;

static_assert(decpomdp::Algorithm<VDN, dm::DecPomdpEnv>);
static_assert(decpomdp::Algorithm<QMIX, dm::DecPomdpEnv>);

dm::DecPomdpEnv two_step() {
  auto model = std::make_shared<const dm::DecPomdp>(dm::load_dpomdp(model_test::data_file("two_step.dpomdp")));
  return dm::DecPomdpEnv(model, dm::DecPomdpEnvOptions{2, dm::HorizonEnd::terminate, true});
}

decpomdp::value::Config small_config() {
  decpomdp::value::Config c;
  c.num_envs = 4;
  c.steps = 3;  // episodes of 2 steps run across iterations
  c.batch_episodes = 8;
  c.buffer_episodes = 20;  // full after a few iterations: overwriting is exercised
  c.target_interval = 3;
  c.epsilon_anneal_steps = 200;
  c.hidden = 16;
  c.recurrent = 8;
  c.mixing_embed = 8;
  c.hypernet_hidden = 8;
  return c;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("decpomdp_value_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

train::Options options_in(const fs::path& dir, std::size_t threads = 1) {
  train::Options o;
  o.output_dir = dir.string();
  o.threads = threads;
  o.eval_interval = 0;
  o.eval_episodes = 2;
  o.checkpoint_interval = 5;
  o.keep_checkpoints = 0;
  o.progress = train::ProgressMode::none;
  return o;
}

template <class A, class Env = dm::DecPomdpEnv>
train::Trainer<Env, A> trainer(const train::Options& options, const decpomdp::value::Config& c = small_config()) {
  return train::Trainer<Env, A>(std::vector<Env>(c.num_envs, Env(two_step())), std::vector<Env>(1, Env(two_step())), c,
                                options);
}

// The two-step game with another global state: the true one-hot shifted by one step, so
// that the state no longer says which game is played; the observations are unchanged.
struct ShiftedState : dm::DecPomdpEnv {
  explicit ShiftedState(dm::DecPomdpEnv env) : dm::DecPomdpEnv(std::move(env)) {}
  void state(std::span<float> out) const {
    dm::DecPomdpEnv::state(out);
    std::rotate(out.begin(), out.begin() + 1, out.end());
  }
};

std::string read_text(const fs::path& p) { return model_test::read_text(p); }

}  // namespace

TEMPLATE_TEST_CASE("A value-decomposition run resumed mid-episode is bit-identical to an uninterrupted one",
                   "[value][train]", VDN, QMIX) {
  const fs::path dir = fresh_dir(std::string(TestType::name()) + "_resume"), again = fresh_dir("reference");
  const std::uint64_t full = 40 * 12;  // 40 iterations of 12 joint steps
  auto first = trainer<TestType>(options_in(dir));
  first.run(decpomdp::Budget{full / 2});
  REQUIRE(first.learner().gradient_steps() > 0);
  auto resumed = trainer<TestType>(options_in(dir));
  resumed.resume(dir);
  resumed.run(decpomdp::Budget{full});
  auto uninterrupted = trainer<TestType>(options_in(again));
  uninterrupted.run(decpomdp::Budget{full});
  CHECK(resumed.learner().gradient_steps() == uninterrupted.learner().gradient_steps());
  CHECK(resumed.learner().actors().net(0).parameters == uninterrupted.learner().actors().net(0).parameters);
  CHECK(read_text(dir / "progress.csv") == read_text(again / "progress.csv"));
  CHECK(read_text(dir / "policy.ckpt") == read_text(again / "policy.ckpt"));
  fs::remove_all(dir);
  fs::remove_all(again);
}

TEST_CASE("QMIX gives the same run for any thread count", "[value][train]") {
  auto one = trainer<QMIX>(options_in({}, 1));
  auto two = trainer<QMIX>(options_in({}, 2));
  one.run(decpomdp::Budget{240});
  two.run(decpomdp::Budget{240});
  CHECK(one.learner().actors().net(0).parameters == two.learner().actors().net(0).parameters);
  const auto& a = one.learner().networks().mixer.nets, &b = two.learner().networks().mixer.nets;
  for (std::size_t k = 0; k < a.size(); ++k) CHECK(a[k].parameters == b[k].parameters);
}

TEST_CASE("QMIX with mix_observations conditions its mixer on the joint observation, never the global state",
          "[value][train]") {
  decpomdp::value::Config c = small_config();
  const auto run = [&]<class Env>(std::type_identity<Env>) {
    auto t = trainer<QMIX, Env>(options_in({}), c);
    t.run(decpomdp::Budget{240});
    REQUIRE(t.learner().gradient_steps() > 0);
    std::vector<decpomdp::nn::Vector<float>> parameters{t.learner().actors().net(0).parameters};
    for (const auto& net : t.learner().networks().mixer.nets) parameters.push_back(net.parameters);
    return parameters;
  };
  const auto true_state = std::type_identity<dm::DecPomdpEnv>{};
  const auto other_state = std::type_identity<ShiftedState>{};
  CHECK(run(true_state) != run(other_state));  // the default mixer reads the state
  c.mix_observations = true;
  CHECK(run(true_state) == run(other_state));
  const auto env = two_step();
  QMIX q(decpomdp::ppo::spaces_of(env), c, 1, 1);
  CHECK(q.networks().mixer.spec.state_size == env.num_agents() * env.observation_size());
}

TEST_CASE("Value learners explore only the actions an agent has", "[value]") {
  // Agent 0 has three actions, agent 1 two: agent 1's third output never gets chosen.
  auto model = std::make_shared<const dm::DecPomdp>(dm::parse_dpomdp(R"(agents: 2
discount: 1
values: reward
states: 2
start: 0
actions:
3
2
observations:
1
1
T: * :
0 1
1 0
O: * : * : 0 0 : 1
R: 2 1 : * : * : * : 1
)",
                                                                   "uneven"));
  const dm::DecPomdpEnv env(model, dm::DecPomdpEnvOptions{3, dm::HorizonEnd::terminate, true});
  decpomdp::value::Config c = small_config();
  c.epsilon_anneal_steps = 0;  // epsilon_finish from the start
  c.epsilon_finish = 1.0;      // every action drawn at random
  train::Trainer<dm::DecPomdpEnv, VDN> t(std::vector<dm::DecPomdpEnv>(c.num_envs, env), {}, c, options_in({}));
  t.run(decpomdp::Budget{600});
  const auto& replay = t.learner().replay();
  REQUIRE(replay.size() > 0);
  std::vector<int> seen(5, 0);
  for (std::size_t i = 0; i < replay.size(); ++i) {
    const auto& actions = replay[i].actions;
    for (std::size_t s = 0; s < actions.size(); s += 2) {
      ++seen[static_cast<std::size_t>(actions[s])];
      ++seen[3 + static_cast<std::size_t>(actions[s + 1])];
    }
  }
  CHECK(seen[0] > 0);
  CHECK(seen[1] > 0);
  CHECK(seen[2] > 0);  // agent 0's third action
  CHECK(seen[3] > 0);
  CHECK(seen[4] > 0);
  CHECK(seen[3] + seen[4] == seen[0] + seen[1] + seen[2]);  // agent 1 never drew a third
}

TEST_CASE("A value learner refuses a bad config and another algorithm's checkpoint", "[value]") {
  const decpomdp::ppo::Spaces spaces = decpomdp::ppo::spaces_of(two_step());
  decpomdp::value::Config c = small_config();
  c.gamma = 1.5;
  CHECK_THROWS_WITH(QMIX(spaces, c, 1, 1), Catch::Contains("qmix: gamma must be in [0, 1]"));
  c = small_config();
  c.batch_episodes = 0;
  CHECK_THROWS_WITH(VDN(spaces, c, 1, 1), Catch::Contains("must be positive"));
  const QMIX qmix(spaces, small_config(), 1, 1);
  decpomdp::nn::Archive archive;
  qmix.write_state(archive);
  VDN vdn(spaces, small_config(), 1, 1);
  CHECK_THROWS_WITH(vdn.read_state(archive), Catch::Contains("another algorithm"));
  QMIX other_seed(spaces, small_config(), 2, 1);
  CHECK_THROWS_WITH(other_seed.read_state(archive), Catch::Contains("another algorithm, config or seed"));
  decpomdp::value::Config mixing_observations = small_config();
  mixing_observations.mix_observations = true;
  QMIX other_config(spaces, mixing_observations, 1, 1);
  CHECK_THROWS_WITH(other_config.read_state(archive), Catch::Contains("another algorithm, config or seed"));
  // A state written before a config field existed ran with its default: it is read.
  nlohmann::json meta = nlohmann::json::parse(archive.text("meta"));
  meta["config"].erase("mix_observations");
  archive.put_text("meta", meta.dump());
  QMIX(spaces, small_config(), 1, 1).read_state(archive);
  CHECK_THROWS_WITH(other_config.read_state(archive), Catch::Contains("another algorithm, config or seed"));
  QMIX same(spaces, small_config(), 1, 1);
  same.read_state(archive);
  CHECK(same.actors().net(0).parameters == qmix.actors().net(0).parameters);
}

TEST_CASE("A value learner's state is read all or nothing", "[value][train]") {
  const fs::path dir = fresh_dir("damaged");
  auto t = trainer<QMIX>(options_in(dir));
  t.run(decpomdp::Budget{120});
  decpomdp::nn::Archive archive("damaged");
  t.learner().write_state(archive);
  // The agents' GRU state of one row, as if the network had another state size: checked
  // after the networks, moments, replay buffer and running episodes were read.
  archive.put<std::uint64_t>("memory/shape", std::vector<std::uint64_t>{small_config().recurrent + 1, 1});
  archive.put<float>("memory/agent", std::vector<float>(small_config().recurrent + 1, 0.0f));
  archive.put<std::uint8_t>("memory/starting", std::vector<std::uint8_t>{1});
  const decpomdp::ppo::Spaces spaces = decpomdp::ppo::spaces_of(two_step());
  QMIX learner(spaces, small_config(), 1, 1);
  const QMIX untouched(spaces, small_config(), 1, 1);
  CHECK_THROWS_WITH(learner.read_state(archive), Catch::Contains("section 'memory/agent' does not fit the agent network"));
  CHECK(learner.actors().net(0).parameters == untouched.actors().net(0).parameters);
  CHECK(learner.actors().net(0).parameters != t.learner().actors().net(0).parameters);
  CHECK(learner.replay().size() == 0);
  fs::remove_all(dir);
}

TEST_CASE("A value learner's policy file is greedy-only: asked to sample, it takes the highest utility",
          "[value][train]") {
  const fs::path dir = fresh_dir("greedy_only");
  auto t = trainer<QMIX>(options_in(dir));
  t.run(decpomdp::Budget{120});
  const auto policy = train::Policy::load(dir / "policy.ckpt");
  REQUIRE(policy.actors().greedy_only());
  const dm::DecPomdpEnv env = two_step();
  decpomdp::Rng rng(4);
  std::vector<float> observations(2 * env.observation_size());
  for (int trial = 0; trial < 20; ++trial) {
    for (float& x : observations) x = static_cast<float>(rng.uniform01());
    policy.begin_episode();
    const std::vector<int> sampled = policy.act(observations, {}, rng, /*greedy=*/false);
    policy.begin_episode();
    CHECK(sampled == policy.act(observations, {}, rng, /*greedy=*/true));
  }
  // Actors made the ordinary way (PPO's) sample as before, and their files say nothing of it.
  decpomdp::Rng init(1);
  decpomdp::nn::MlpSpec hidden;
  hidden.hidden = {4};
  const decpomdp::ppo::Actors ppo_actors(policy.spaces(), true, true, hidden, init);
  decpomdp::nn::Archive archive;
  ppo_actors.save(archive);
  CHECK_FALSE(ppo_actors.greedy_only());
  CHECK(archive.text("policy/meta").find("greedy_only") == std::string::npos);
  fs::remove_all(dir);
}
