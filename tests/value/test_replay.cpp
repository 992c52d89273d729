// The episode replay buffer: capacity, uniform sampling, and saving with a checkpoint.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/random.hpp>
#include <decpomdp/value/replay.hpp>

namespace {

namespace value = decpomdp::value;

const value::StepShape shape{/*agents=*/2, /*observation=*/3, /*state=*/2, /*actions=*/4};

// An episode of `length` steps whose every value encodes `id`.
value::Episode episode(std::size_t length, float id) {
  value::Episode e;
  e.observations.assign((length + 1) * 2 * 3, id);
  e.states.assign((length + 1) * 2, id + 0.5f);
  e.masks.assign((length + 1) * 2 * 4, 1);
  e.actions.assign(length * 2, static_cast<std::int32_t>(id));
  e.rewards.assign(length, -id);
  e.terminated = length % 2 == 0;
  return e;
}

}  // namespace

TEST_CASE("A full replay buffer replaces its oldest episode", "[value][replay]") {
  value::EpisodeReplay replay(3, shape);
  for (int i = 0; i < 5; ++i) replay.add(episode(static_cast<std::size_t>(i + 1), static_cast<float>(i)));
  REQUIRE(replay.size() == 3);
  // Episodes 0 and 1 were overwritten by 3 and 4, in their slots.
  CHECK(replay[0].rewards.front() == -3.0f);
  CHECK(replay[1].rewards.front() == -4.0f);
  CHECK(replay[2].rewards.front() == -2.0f);
  CHECK(replay[2].length() == 3);
}

TEST_CASE("Replay sampling is uniform over the held episodes and seeded", "[value][replay]") {
  value::EpisodeReplay replay(10, shape);
  for (int i = 0; i < 4; ++i) replay.add(episode(2, static_cast<float>(i)));
  decpomdp::Rng a(7), b(7);
  const auto first = replay.sample(4000, a);
  CHECK(first == replay.sample(4000, b));
  std::vector<int> counts(4, 0);
  for (std::size_t i : first) ++counts.at(i);
  for (int c : counts) CHECK(c == Approx(1000).margin(120));
}

TEST_CASE("A saved replay buffer loads back episode for episode", "[value][replay]") {
  value::EpisodeReplay replay(3, shape);
  for (int i = 0; i < 4; ++i) replay.add(episode(static_cast<std::size_t>(i), static_cast<float>(i)));
  decpomdp::nn::Archive archive;
  replay.save(archive, "replay");
  value::EpisodeReplay back(3, shape);
  back.load(archive, "replay");
  REQUIRE(back.size() == replay.size());
  for (std::size_t i = 0; i < replay.size(); ++i) {
    CHECK(back[i].observations == replay[i].observations);
    CHECK(back[i].states == replay[i].states);
    CHECK(back[i].masks == replay[i].masks);
    CHECK(back[i].actions == replay[i].actions);
    CHECK(back[i].rewards == replay[i].rewards);
    CHECK(back[i].terminated == replay[i].terminated);
  }
  // The write position came back too: the next episode replaces the same one in both.
  replay.add(episode(1, 9.0f));
  back.add(episode(1, 9.0f));
  for (std::size_t i = 0; i < replay.size(); ++i) CHECK(back[i].rewards == replay[i].rewards);
  // Another step shape does not fit the stored arrays.
  value::EpisodeReplay other(3, value::StepShape{2, 4, 2, 4});
  CHECK_THROWS_WITH(other.load(archive, "replay"), Catch::Contains("do not fit"));
}

TEST_CASE("The replay buffer refuses an episode that does not fit its shape", "[value][replay]") {
  value::EpisodeReplay replay(3, shape);
  value::Episode bad = episode(2, 1.0f);
  bad.states.pop_back();
  CHECK_THROWS_WITH(replay.add(bad), Catch::Contains("do not fit"));
  CHECK_THROWS_AS(value::EpisodeReplay(0, shape), std::invalid_argument);
}
