#include <cstdint>
#include <span>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/ppo/actors.hpp>

#include "tasks.hpp"

namespace ppo = decpomdp::ppo;
namespace nn = decpomdp::nn;

namespace {

ppo::Actors make(bool share, bool id, std::uint64_t seed = 1) {
  decpomdp::Rng rng{seed};
  tasks::Picky three;  // three agents with 3, 5 and 7 actions
  three.agents = 3;
  return ppo::Actors(ppo::spaces_of(three), share, id, nn::MlpSpec{.hidden = {16}, .output_gain = 1.0}, rng);
}

std::vector<float> random_observations(std::size_t n, decpomdp::Rng& rng) {
  std::vector<float> v(n);
  for (float& x : v) x = static_cast<float>(rng.normal());
  return v;
}

}  // namespace

TEST_CASE("Each agent's action depends on its own observation only", "[ppo][actors]") {
  for (bool share : {true, false}) {
    const ppo::Actors actors = make(share, share);
    ppo::ActWorkspace ws;
    decpomdp::Rng data{3};
    const std::size_t obs = actors.spaces().observation_size;
    std::vector<float> joint = random_observations(3 * obs, data);
    std::vector<int> together(3), changed(3), alone(1);
    decpomdp::Rng r1{5}, r2{5};
    actors.act(joint, {}, together, r1, true, ws);
    // Another observation for agent 2 changes nothing for agents 0 and 1.
    for (std::size_t i = 2 * obs; i < 3 * obs; ++i) joint[i] += 3.0f;
    actors.act(joint, {}, changed, r2, true, ws);
    CHECK(together[0] == changed[0]);
    CHECK(together[1] == changed[1]);
    // Rows of several environments: row r is agent r % 3.
    std::vector<float> two_envs(joint);
    two_envs.insert(two_envs.end(), joint.begin(), joint.end());
    std::vector<int> six(6);
    actors.act(two_envs, {}, six, r1, true, ws);
    CHECK(six[3] == six[0]);
    CHECK(six[5] == changed[2]);
  }
}

TEST_CASE("Actions respect every agent's action count and the environment's mask", "[ppo][actors]") {
  const ppo::Actors actors = make(true, false);
  CHECK(actors.spaces().action_counts == std::vector<std::size_t>{3, 5, 7});
  ppo::ActWorkspace ws;
  decpomdp::Rng data{7}, rng{8};
  const std::size_t width = actors.spaces().action_width;
  std::vector<int> actions(3);
  std::vector<std::uint8_t> mask(3 * width);
  for (int trial = 0; trial < 3000; ++trial) {
    const auto obs = random_observations(3 * actors.spaces().observation_size, data);
    const bool masked = trial % 2 == 0;
    for (auto& m : mask) m = static_cast<std::uint8_t>(data.uniform_int(2));
    for (std::size_t a = 0; a < 3; ++a) mask[a * width + data.uniform_int(actors.spaces().action_counts[a])] = 1;
    actors.act(obs, masked ? std::span<const std::uint8_t>(mask) : std::span<const std::uint8_t>{}, actions, rng,
               trial % 3 == 0, ws);
    for (std::size_t a = 0; a < 3; ++a) {
      REQUIRE(static_cast<std::size_t>(actions[a]) < actors.spaces().action_counts[a]);
      if (masked) REQUIRE(mask[a * width + static_cast<std::size_t>(actions[a])] == 1);
    }
  }
}

TEST_CASE("A mask that leaves an agent nothing is an error", "[ppo][actors]") {
  const ppo::Actors actors = make(true, false);
  ppo::ActWorkspace ws;
  decpomdp::Rng rng{1};
  const std::size_t width = actors.spaces().action_width;
  std::vector<std::uint8_t> mask(3 * width, 1);
  for (std::size_t i = 0; i < 3; ++i) mask[i] = 0;  // agent 0's three actions are all masked
  std::vector<float> obs(3 * actors.spaces().observation_size, 0.0f);
  std::vector<int> actions(3);
  CHECK_THROWS_WITH(actors.act(obs, mask, actions, rng, false, ws), Catch::Contains("agent 0 allows no action"));
  std::vector<int> wrong(2);
  CHECK_THROWS_WITH(actors.act(obs, {}, wrong, rng, false, ws), Catch::Contains("multiple of 3"));
}

TEST_CASE("Actors round-trip through an archive", "[ppo][actors]") {
  for (bool share : {true, false}) {
    const ppo::Actors actors = make(share, true, 11);
    nn::Archive a;
    actors.save(a);
    const ppo::Actors back = ppo::Actors::load(nn::Archive::parse(a.bytes(), "memory"));
    CHECK(back.groups() == actors.groups());
    CHECK(back.agent_id() == actors.agent_id());
    for (std::size_t g = 0; g < actors.groups(); ++g) CHECK(back.net(g).parameters == actors.net(g).parameters);
  }
  nn::Archive empty("empty.ckpt");
  CHECK_THROWS_WITH(ppo::Actors::load(empty), Catch::Contains("empty.ckpt: holds no policy"));
}

TEST_CASE("A recurrent actor carries each row's state to its next step and forgets it at an episode start",
          "[ppo][actors][recurrent]") {
  decpomdp::Rng init{21};
  tasks::Recall recall;  // two agents
  const ppo::Actors actors(ppo::spaces_of(recall), true, true,
                           nn::MlpSpec{.hidden = {16}, .output_gain = 3.0, .recurrent = 8}, init);
  REQUIRE(actors.recurrent() == 8);
  decpomdp::Rng data{22};
  const std::size_t obs = actors.spaces().observation_size;
  std::vector<std::vector<float>> steps;
  for (int t = 0; t < 6; ++t) steps.push_back(random_observations(2 * obs, data));
  // The logits (as greedy actions of many draws would show) depend on the history: compare
  // the workspace's states instead, which are the history's summary.
  auto states_after = [&](std::size_t from, ppo::ActWorkspace& ws) {
    std::vector<int> actions(2);
    decpomdp::Rng unused{0};
    for (std::size_t t = from; t < steps.size(); ++t) actors.act(steps[t], {}, actions, unused, true, ws);
    return nn::Matrix<float>(ws.memory.leftCols(2));
  };
  ppo::ActWorkspace whole, tail;
  const nn::Matrix<float> after_all = states_after(0, whole);
  const nn::Matrix<float> after_tail = states_after(3, tail);
  CHECK((after_all - after_tail).cwiseAbs().maxCoeff() > 1e-4);  // the first steps are remembered
  // begin_episode() makes the workspace forget: the same steps then give the same states.
  ppo::Actors::begin_episode(whole);
  CHECK(states_after(3, whole) == after_tail);
  // One robot acting alone (act_agent, its own workspace) keeps the same state as its row.
  ppo::ActWorkspace robot;
  decpomdp::Rng unused{0};
  for (std::size_t t = 3; t < steps.size(); ++t) {
    (void)actors.act_agent(1, std::span<const float>(steps[t]).subspan(obs, obs), {}, unused, true, robot);
  }
  CHECK(robot.memory.col(1) == after_tail.col(1));
  // The recurrent spec survives a save and load.
  nn::Archive a;
  actors.save(a);
  const ppo::Actors back = ppo::Actors::load(nn::Archive::parse(a.bytes(), "memory"));
  CHECK(back.recurrent() == 8);
  CHECK(back.net(0).parameters == actors.net(0).parameters);
}

TEST_CASE("Actors that share one network without agent ids act for a team of any size", "[ppo][actors]") {
  decpomdp::Rng init{31};
  tasks::Recall recall;  // two agents with the same actions
  const ppo::Actors actors(ppo::spaces_of(recall), true, false,
                           nn::MlpSpec{.hidden = {16}, .output_gain = 3.0, .recurrent = 8}, init);
  REQUIRE(actors.serves_any_team());
  const ppo::Actors five = actors.for_team(5);
  CHECK(five.spaces().agents == 5);
  CHECK(five.spaces().action_counts == std::vector<std::size_t>(5, actors.spaces().action_counts[0]));
  CHECK(five.spaces().observation_size == actors.spaces().observation_size);
  // Every row of the larger team gets what the two-agent actors give a row of the same
  // observation, step after step (the recurrent state included).
  decpomdp::Rng data{32};
  const std::size_t obs = actors.spaces().observation_size;
  ppo::ActWorkspace ws_five;
  std::vector<ppo::ActWorkspace> ws_rows(5);  // the two-agent actors, one robot on board each
  for (int t = 0; t < 4; ++t) {
    const std::vector<float> rows = random_observations(5 * obs, data);
    std::vector<int> by_five(5);
    decpomdp::Rng r1{33 + static_cast<std::uint64_t>(t)}, r2{33 + static_cast<std::uint64_t>(t)};
    five.act(rows, {}, by_five, r1, false, ws_five);
    for (std::size_t r = 0; r < 5; ++r) {
      CHECK(by_five[r] == actors.act_agent(0, std::span<const float>(rows).subspan(r * obs, obs), {}, r2, false, ws_rows[r]));
    }
  }
  // Agent ids, networks per agent or agents with different actions tie the actors to their team.
  const ppo::Actors with_ids(ppo::spaces_of(recall), true, true, nn::MlpSpec{.hidden = {16}}, init);
  CHECK_FALSE(with_ids.serves_any_team());
  CHECK_THROWS_WITH(with_ids.for_team(3), Catch::Contains("only actors that share one network without agent ids"));
  CHECK_FALSE(make(false, false).serves_any_team());
  CHECK_FALSE(make(true, false).serves_any_team());  // 3, 5 and 7 actions
}
