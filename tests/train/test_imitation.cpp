#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/train/imitation.hpp>

#include "common.hpp"

namespace ppo = decpomdp::ppo;
namespace train = decpomdp::train;

namespace {

// Two agents, 5 observation values, 4 actions (agent 1 has only 3). The teacher's rule:
// the action of the largest of the first actions' values, among the allowed ones.
ppo::Spaces spaces() { return {.agents = 2, .observation_size = 5, .state_size = 1, .action_width = 4, .action_counts = {4, 3}}; }

int teacher(const std::vector<float>& obs, const std::vector<std::uint8_t>& mask, std::size_t count) {
  int best = -1;
  for (std::size_t a = 0; a < count; ++a) {
    if (mask[a] != 0 && (best < 0 || obs[a] > obs[static_cast<std::size_t>(best)])) best = static_cast<int>(a);
  }
  return best;
}

train::Demonstrations demonstrations(std::size_t n, decpomdp::Rng& rng) {
  train::Demonstrations d(spaces());
  std::vector<float> obs(5);
  std::vector<std::uint8_t> mask(4);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t agent = i % 2;
    const std::size_t count = spaces().action_counts[agent];
    for (float& v : obs) v = static_cast<float>(rng.normal());
    for (std::size_t a = 0; a < 4; ++a) mask[a] = a < count && rng.uniform01() < 0.8 ? 1 : 0;
    mask[rng.uniform_int(count)] = 1;
    d.add(agent, obs, mask, teacher(obs, mask, count));
  }
  return d;
}

ppo::Actors fresh_actors(std::uint64_t seed) {
  decpomdp::Rng init{seed};
  return ppo::Actors(spaces(), true, true, {.hidden = {32, 32}, .input_norm = true, .output_gain = 0.01}, init);
}

// Share of held-out samples on which the greedy policy takes the teacher's action.
double agreement(const ppo::Actors& actors, const train::Demonstrations& held_out) {
  ppo::ActWorkspace ws;
  decpomdp::Rng unused{0};
  std::size_t same = 0;
  for (std::size_t i = 0; i < held_out.size(); ++i) {
    same += actors.act_agent(held_out.agent(i), held_out.observation(i), held_out.mask(i), unused, true, ws) ==
            held_out.action(i);
  }
  return static_cast<double>(same) / static_cast<double>(held_out.size());
}

}  // namespace

TEST_CASE("Behaviour cloning learns the teacher's rule and keeps to the masks", "[train][imitation]") {
  decpomdp::Rng rng{3};
  const train::Demonstrations data = demonstrations(4000, rng);
  const train::Demonstrations held_out = demonstrations(1000, rng);
  ppo::Actors actors = fresh_actors(1);
  const double before = agreement(actors, held_out);
  train::Imitation imitation(actors);
  decpomdp::Rng order{4};
  const train::ImitationReport report = imitation.fit(actors, data, {.epochs = 30, .minibatch_size = 256}, order);
  CHECK(report.samples == 4000);
  CHECK(report.gradient_steps == 30 * 16);  // 4000 samples in minibatches of 256: 16 per epoch
  CHECK(report.accuracy > 0.9);
  CHECK(report.loss < 0.3);
  CHECK(before < 0.6);
  CHECK(agreement(actors, held_out) > 0.9);  // act_agent applies the mask: never a forbidden action
}

TEST_CASE("Behaviour cloning is a function of its seed and continues across calls", "[train][imitation]") {
  decpomdp::Rng rng{5};
  const train::Demonstrations data = demonstrations(600, rng);
  auto fitted = [&](std::uint64_t seed, std::size_t calls) {
    ppo::Actors actors = fresh_actors(2);
    train::Imitation imitation(actors);
    decpomdp::Rng order{seed};
    for (std::size_t c = 0; c < calls; ++c) imitation.fit(actors, data, {.epochs = 2, .minibatch_size = 100}, order);
    return actors.net(0).parameters;
  };
  CHECK(fitted(7, 1) == fitted(7, 1));
  CHECK(fitted(7, 1) != fitted(8, 1));
  CHECK(fitted(7, 2) != fitted(7, 1));
}

TEST_CASE("Epoch samples bound each epoch's work; by default every sample is used", "[train][imitation]") {
  decpomdp::Rng rng{9};
  const train::Demonstrations data = demonstrations(4000, rng);
  const train::Demonstrations held_out = demonstrations(1000, rng);
  auto fitted = [&](std::size_t epoch_samples, train::ImitationReport& report) {
    ppo::Actors actors = fresh_actors(3);
    train::Imitation imitation(actors);
    decpomdp::Rng order{10};
    report = imitation.fit(actors, data, {.epochs = 24, .minibatch_size = 256, .epoch_samples = epoch_samples}, order);
    return actors;
  };
  train::ImitationReport all, more, quarter;
  const ppo::Actors everything = fitted(0, all);
  CHECK(fitted(4000, more).net(0).parameters == everything.net(0).parameters);  // as many as there are: all
  CHECK(all.last_epoch == 4000);
  const ppo::Actors drawn = fitted(1000, quarter);
  CHECK(quarter.samples == 4000);
  CHECK(quarter.last_epoch == 1000);
  CHECK(quarter.gradient_steps == 24 * 4);  // 1000 samples in minibatches of 256
  CHECK(all.gradient_steps == 24 * 16);
  CHECK(drawn.net(0).parameters != everything.net(0).parameters);
  CHECK(agreement(drawn, held_out) > 0.85);  // six passes' worth of fresh draws still learn the rule
}

TEST_CASE("Demonstrations refuse samples that do not fit", "[train][imitation]") {
  train::Demonstrations d(spaces());
  const std::vector<float> obs(5, 0.0f);
  const std::vector<std::uint8_t> mask{1, 0, 1, 0};
  CHECK_NOTHROW(d.add(0, obs, mask, 2));
  CHECK_NOTHROW(d.add(0, obs, {}, 3));
  CHECK_THROWS_AS(d.add(0, obs, mask, 1), std::invalid_argument);                        // masked
  CHECK_THROWS_AS(d.add(1, obs, {}, 3), std::invalid_argument);                          // agent 1 has 3 actions
  CHECK_THROWS_AS(d.add(2, obs, {}, 0), std::invalid_argument);                          // no agent 2
  CHECK_THROWS_AS(d.add(0, std::vector<float>(4, 0.0f), {}, 0), std::invalid_argument);  // short observation
  CHECK(d.size() == 2);
  CHECK(d.mask(1)[3] == 1);  // an empty mask allows everything
  decpomdp::Rng init{1};
  ppo::Actors other(ppo::Spaces{.agents = 2, .observation_size = 6, .state_size = 1, .action_width = 4,
                                .action_counts = {4, 3}},
                    true, false, {.hidden = {4}}, init);
  train::Imitation imitation(other);
  decpomdp::Rng order{1};
  CHECK_THROWS_AS(imitation.fit(other, d, {}, order), std::invalid_argument);
}

TEST_CASE("A trainer starts from given actors, and only before it runs", "[train][imitation]") {
  const auto dir = testing::fresh_dir("start_from");
  train::Trainer<tasks::Goals, decpomdp::MAPPO> trainer(std::vector<tasks::Goals>(4), {}, testing::small_config(),
                                                        testing::small_options(dir));
  const ppo::Actors start = train::Trainer<tasks::Goals, decpomdp::MAPPO>(
                                std::vector<tasks::Goals>(4), {}, testing::small_config(), testing::small_options("", 99))
                                .learner()
                                .actors();
  REQUIRE(start.net(0).parameters != trainer.learner().actors().net(0).parameters);
  trainer.start_from(start);
  CHECK(trainer.learner().actors().net(0).parameters == start.net(0).parameters);
  // Checkpoints hold the given actors: the first one, before any update, is them.
  trainer.run(decpomdp::Budget{0});
  CHECK(train::Policy::load(dir / "policy.ckpt").actors().net(0).parameters == start.net(0).parameters);
  CHECK_THROWS_AS(trainer.start_from(start), std::logic_error);
  // Claiming a folder that holds a run is refused, every time it is tried.
  train::Trainer<tasks::Goals, decpomdp::MAPPO> again(std::vector<tasks::Goals>(4), {}, testing::small_config(),
                                                      testing::small_options(dir));
  CHECK_THROWS_AS(again.prepare_output(), std::runtime_error);
  CHECK_THROWS_AS(again.prepare_output(), std::runtime_error);
  ppo::Config wider = testing::small_config();
  wider.hidden_sizes = {16};
  train::Trainer<tasks::Goals, decpomdp::MAPPO> narrow(std::vector<tasks::Goals>(4), {}, wider,
                                                       testing::small_options(""));
  CHECK_THROWS_AS(narrow.start_from(start), std::invalid_argument);
  // Settings that take the start's network train it; the training settings stay.
  wider.recurrent = 8;
  wider.actor_learning_rate = 0.5;
  const ppo::Config adopted = ppo::with_network_of(wider, start);
  CHECK(adopted.hidden_sizes == testing::small_config().hidden_sizes);
  CHECK(adopted.recurrent == 0);
  CHECK(adopted.actor_learning_rate == 0.5);
  train::Trainer<tasks::Goals, decpomdp::MAPPO> same(std::vector<tasks::Goals>(4), {}, adopted,
                                                     testing::small_options(""));
  same.start_from(start);
  CHECK(same.learner().actors().net(0).parameters == start.net(0).parameters);
  std::filesystem::remove_all(dir);
}

TEST_CASE("A recurrent student learns from whole episodes what a feed-forward one cannot", "[train][imitation][recurrent]") {
  // The teacher answers every step of an episode with a cue the agents see at its first step
  // only; some steps carry no label. A feed-forward student can be right by chance after the
  // first step, a recurrent one always.
  const ppo::Spaces recall = ppo::spaces_of(tasks::Recall{});
  auto episodes = [&](std::size_t count, decpomdp::Rng& rng) {
    train::Demonstrations d(recall);
    std::vector<float> obs(recall.observation_size);
    for (std::size_t e = 0; e < count; ++e) {
      d.start_episode();
      const int cue[2] = {static_cast<int>(rng.uniform_int(3)), static_cast<int>(rng.uniform_int(3))};
      const std::size_t length = 6 + rng.uniform_int(30);  // 6 to 35 steps: sequences of 16 and shorter
      for (std::size_t t = 0; t < length; ++t) {
        for (std::size_t a = 0; a < 2; ++a) {
          std::fill(obs.begin(), obs.end(), 0.0f);
          if (t == 0) obs[static_cast<std::size_t>(cue[a])] = 1.0f;
          if (t % 5 == 4) {
            d.add_unlabelled(a, obs, {});
          } else {
            d.add(a, obs, {}, cue[a]);
          }
        }
      }
    }
    return d;
  };
  decpomdp::Rng rng{31};
  const train::Demonstrations data = episodes(200, rng);
  CHECK(data.labelled() < data.size());
  CHECK(data.starts_episode(0));
  CHECK(data.starts_episode(1));  // each agent's first step
  CHECK_FALSE(data.starts_episode(2));
  auto accuracy = [&](std::size_t recurrent) {
    decpomdp::Rng init{32};
    ppo::Actors actors(recall, true, false, {.hidden = {32}, .output_gain = 0.01, .recurrent = recurrent}, init);
    train::Imitation imitation(actors);
    decpomdp::Rng order{33};
    const train::ImitationConfig config{.epochs = 25, .minibatch_size = 256, .learning_rate = 3e-3};
    const train::ImitationReport report = imitation.fit(actors, data, config, order);
    CHECK(report.samples == data.labelled());
    return report.accuracy;
  };
  const double feed_forward = accuracy(0), recurrent = accuracy(16);
  INFO("feed-forward " << feed_forward << ", recurrent " << recurrent);
  CHECK(feed_forward < 0.55);
  CHECK(recurrent > 0.97);

  // Each epoch may pass over a random draw of whole episodes instead: at least the samples
  // asked for, short of all, and what they teach is the same.
  decpomdp::Rng init{32};
  ppo::Actors actors(recall, true, false, {.hidden = {32}, .output_gain = 0.01, .recurrent = 16}, init);
  train::Imitation imitation(actors);
  decpomdp::Rng order{34};
  const std::size_t quarter = data.labelled() / 4;
  const train::ImitationConfig config{.epochs = 100, .minibatch_size = 256, .learning_rate = 3e-3, .epoch_samples = quarter};
  const train::ImitationReport report = imitation.fit(actors, data, config, order);
  CHECK(report.last_epoch >= quarter);
  CHECK(report.last_epoch < quarter + 60);  // the last episode drawn holds fewer than 60 labels
  CHECK(report.accuracy > 0.97);
}

TEST_CASE("Label weights make a teacher action's samples count more", "[train][imitation]") {
  // One observation, labelled 0 or 1 at random: the fitted policy's chance of action 1 is
  // its labels' weighted share, about 3/4 when they weigh 3 and 1/2 unweighted, for a
  // feed-forward and a recurrent student alike.
  const ppo::Spaces one{.agents = 1, .observation_size = 2, .state_size = 1, .action_width = 3, .action_counts = {3}};
  decpomdp::Rng rng{41};
  train::Demonstrations data(one);
  const std::vector<float> obs(2, 0.0f);
  double ones = 0;
  for (std::size_t e = 0; e < 2000; ++e) {
    data.start_episode();  // episodes of one step: a recurrent student cannot learn the labels' order either
    const int label = rng.uniform01() < 0.5 ? 0 : 1;
    ones += label;
    data.add(0, obs, {}, label);
  }
  const double zeros = 2000 - ones;
  auto chance_of_one = [&](std::size_t recurrent, const std::vector<double>& weights) {
    decpomdp::Rng init{42};
    ppo::Actors actors(one, true, false, {.hidden = {16}, .output_gain = 0.01, .recurrent = recurrent}, init);
    train::Imitation imitation(actors);
    decpomdp::Rng order{43};
    imitation.fit(actors, data,
                  {.epochs = 40, .minibatch_size = 256, .learning_rate = 3e-3, .label_weights = weights}, order);
    ppo::ActWorkspace ws;
    decpomdp::Rng draws{44};
    int drawn = 0;
    for (int k = 0; k < 4000; ++k) {
      ppo::Actors::begin_episode(ws);
      drawn += actors.act_agent(0, obs, {}, draws, /*greedy=*/false, ws) == 1;
    }
    return drawn / 4000.0;
  };
  for (const std::size_t recurrent : {std::size_t{0}, std::size_t{8}}) {
    INFO("recurrent " << recurrent);
    CHECK(chance_of_one(recurrent, {}) == Approx(ones / 2000).margin(0.04));
    CHECK(chance_of_one(recurrent, {1, 3, 1}) == Approx(3 * ones / (3 * ones + zeros)).margin(0.04));
    CHECK(chance_of_one(recurrent, {0, 1, 1}) > 0.95);  // the samples of action 0 teach nothing
  }
  ppo::Actors actors = fresh_actors(1);
  train::Imitation imitation(actors);
  decpomdp::Rng order{1};
  const train::Demonstrations four = demonstrations(100, rng);
  CHECK_THROWS_WITH(imitation.fit(actors, four, {.label_weights = {1, 1, 1}}, order),
                    Catch::Contains("3 weights for 4 actions"));
  CHECK_THROWS_WITH(imitation.fit(actors, four, {.label_weights = {1, -1, 1, 1}}, order),
                    Catch::Contains("label_weights[1]"));
}
