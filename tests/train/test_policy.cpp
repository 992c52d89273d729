#include <filesystem>
#include <span>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "common.hpp"

using namespace testing;
namespace train = decpomdp::train;

TEST_CASE("A policy loads from policy.ckpt and from a checkpoint and acts like the learner", "[train][policy]") {
  const fs::path dir = fresh_dir("policy");
  auto trainer = goals_trainer(small_options(dir));
  trainer.run(decpomdp::Budget{1024});
  const train::Policy from_policy = train::Policy::load(dir / "policy.ckpt");
  const train::Policy from_checkpoint = train::Policy::load(*train::latest_checkpoint(dir));
  const train::Policy live = trainer.policy();
  tasks::Goals env;
  from_policy.check(env);
  decpomdp::Rng data{4};
  std::vector<float> obs(2 * env.observation_size());
  for (int trial = 0; trial < 50; ++trial) {
    env.reset(data(), obs);
    decpomdp::Rng r1{1}, r2{1}, r3{1};
    const auto a = from_policy.act(obs, {}, r1, false);
    CHECK(a == from_checkpoint.act(obs, {}, r2, false));
    CHECK(a == live.act(obs, {}, r3, false));
    CHECK(a.size() == 2);
    // Each agent on board, from its own observation alone, picks what the joint call picks.
    const auto joint = from_policy.act(obs, {}, r1, true);
    for (std::size_t agent = 0; agent < 2; ++agent) {
      const std::span<const float> own(obs.data() + agent * env.observation_size(), env.observation_size());
      CHECK(from_policy.act_agent(agent, own, {}, r1, true) == joint[agent]);
    }
  }
  decpomdp::Rng rng{1};
  CHECK_THROWS_WITH(from_policy.act_agent(2, std::span<const float>(obs).first(env.observation_size()), {}, rng, true),
                    Catch::Contains("act_agent: agent 2 of 2"));
  // A policy file written by save() reads back the same.
  const fs::path copy = dir / "copy.ckpt";
  from_policy.save(copy);
  CHECK(train::Policy::load(copy).actors().net(0).parameters == live.actors().net(0).parameters);
  CHECK(train::Policy::load(copy).environment().is_null());
  // The environment description travels with the file.
  train::Policy described = from_policy;
  described.set_environment({{"agents", 2}, {"mask", "knowledge"}});
  described.save(copy);
  CHECK(train::Policy::load(copy).environment() == nlohmann::json{{"agents", 2}, {"mask", "knowledge"}});
  fs::remove_all(dir);
}

TEST_CASE("A policy refuses environments of other sizes and unreadable files", "[train][policy]") {
  auto trainer = goals_trainer(small_options(""));
  const train::Policy policy = trainer.policy();
  tasks::Goals longer;
  longer.length = 9;
  CHECK_THROWS_WITH(policy.check(longer), Catch::Contains("policy was trained for spaces"));
  CHECK_THROWS_WITH(train::Policy::load("/nonexistent/policy.ckpt"), Catch::Contains("cannot open"));
  const fs::path dir = fresh_dir("not_a_policy");
  fs::create_directories(dir);
  decpomdp::nn::Archive other;
  other.put_text("meta", "{}");
  other.write(dir / "other.ckpt");
  CHECK_THROWS_WITH(train::Policy::load(dir / "other.ckpt"), Catch::Contains("holds no policy"));
  fs::remove_all(dir);
}
