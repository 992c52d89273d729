// DAgger from the greedy planner or the team's plans: what the recorder and the plans teacher
// label, that the result does not depend on the threads, and that the student learns to cover.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include <decpomdp/ppo/spaces.hpp>
#include <decpomdp/smorphi/imitation.hpp>
#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/world.hpp>

namespace sm = decpomdp::smorphi;
namespace ppo = decpomdp::ppo;

namespace {

std::vector<sm::World> worlds(int max_steps = 400) {
  const auto maps = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps";
  sm::WorldConfig config;
  config.robots = 2;
  config.mask = sm::MaskMode::knowledge;
  config.max_steps = max_steps;
  std::vector<sm::World> out;
  for (const char* name : {"train/13_1.map", "train/13_2.map"}) {
    out.push_back(sm::make_world(
        std::make_shared<const sm::MapData>(sm::load_map(maps / name), sm::ShapeSet::smorphi()), config));
  }
  return out;
}

ppo::Actors fresh_student(const sm::World& world) {
  decpomdp::Rng init{11};
  return ppo::Actors(ppo::spaces_of(world), true, false, {.hidden = {32, 32}, .input_norm = true, .output_gain = 0.01},
                     init);
}

bool same(const decpomdp::train::Demonstrations& a, const decpomdp::train::Demonstrations& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.agent(i) != b.agent(i) || a.action(i) != b.action(i) || a.starts_episode(i) != b.starts_episode(i) ||
        !std::ranges::equal(a.observation(i), b.observation(i)) || !std::ranges::equal(a.mask(i), b.mask(i))) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("The planner's own episodes label every robot's every step it can learn", "[smorphi][imitation]") {
  const auto w = worlds();
  decpomdp::ThreadPool pool(1);
  const ppo::Spaces spaces = ppo::spaces_of(w.front());
  const sm::DemonstrationRound round = sm::demonstrate(w, sm::GreedyOptions{}, nullptr, 1.0, 4, 21, pool, spaces);
  REQUIRE(round.episodes.episodes.size() == 4);
  CHECK(round.episodes.success_rate == 1.0);  // the planner covers both maps
  std::size_t steps = 0;
  for (const sm::EpisodeResult& e : round.episodes.episodes) steps += static_cast<std::size_t>(e.steps);
  // Every step of every robot is kept, in order; the unlearnable ones without a label.
  CHECK(round.demonstrations.size() == 2 * steps);
  CHECK(round.demonstrations.labelled() + round.unlearnable == 2 * steps);
  std::size_t starts = 0;
  for (std::size_t i = 0; i < round.demonstrations.size(); ++i) {
    starts += round.demonstrations.starts_episode(i) ? 1 : 0;
    if (round.demonstrations.action(i) < 0) continue;
    REQUIRE(round.demonstrations.mask(i)[static_cast<std::size_t>(round.demonstrations.action(i))] == 1);
  }
  CHECK(starts == 2 * 4);  // each robot's first step of each episode
  // The planner's episodes are the ones evaluate() plays with it.
  sm::World first = w.front();
  sm::GreedyController planner;
  const sm::EpisodeResult alone = sm::run_episode(first, planner, sm::episode_seed(21, 0), sm::controller_seed(21, 0));
  CHECK(alone.steps == round.episodes.episodes.front().steps);
}

TEST_CASE("Demonstrations with a student acting are the same on any number of threads", "[smorphi][imitation]") {
  const auto w = worlds();
  const ppo::Actors student = fresh_student(w.front());
  const ppo::Spaces spaces = ppo::spaces_of(w.front());
  decpomdp::ThreadPool one(1), two(2);
  const auto a = sm::demonstrate(w, sm::GreedyOptions{}, &student, 0.5, 3, 5, one, spaces);
  const auto b = sm::demonstrate(w, sm::GreedyOptions{}, &student, 0.5, 3, 5, two, spaces);
  const auto c = sm::demonstrate(w, sm::GreedyOptions{}, &student, 0.5, 3, 6, one, spaces);
  CHECK(same(a.demonstrations, b.demonstrations));
  CHECK_FALSE(same(a.demonstrations, c.demonstrations));
  // So with a recurrent student, whose state each episode starts afresh.
  decpomdp::Rng init{9};
  const ppo::Actors recurrent(spaces, true, false, {.hidden = {32}, .output_gain = 0.01, .recurrent = 16}, init);
  CHECK(same(sm::demonstrate(w, sm::GreedyOptions{}, &recurrent, 0.5, 3, 5, one, spaces).demonstrations,
             sm::demonstrate(w, sm::GreedyOptions{}, &recurrent, 0.5, 3, 5, two, spaces).demonstrations));
  // Half the steps are the untrained student's: slower than the planner alone.
  const auto planner = sm::demonstrate(w, sm::GreedyOptions{}, nullptr, 1.0, 3, 5, one, spaces);
  CHECK(a.episodes.mean_steps > planner.episodes.mean_steps);
}

TEST_CASE("The plans teacher labels each robot's next-step plan, the greedy planner's action without one",
          "[smorphi][imitation]") {
  // The teacher's world observes as the paper says; its twin, the same world from the same
  // seed, also observes each robot's plan that gives way (the world computes it), and both
  // take the teacher's actions.
  const auto map = std::make_shared<const sm::MapData>(
      sm::load_map(std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps/train/13_1.map"),
      sm::ShapeSet::smorphi());
  sm::WorldConfig config;
  config.robots = 2;
  config.mask = sm::MaskMode::knowledge;
  config.max_steps = 300;
  sm::World paper = sm::make_world(map, config);
  config.next_step = config.share_shapes = config.give_way = true;
  sm::World twin = sm::make_world(map, config);
  const std::size_t width = paper.max_action_count();
  std::vector<float> seen(2 * paper.observation_size()), seen_by_twin(2 * twin.observation_size()), rewards(2);
  std::vector<std::uint8_t> mask(2 * width, 1);
  std::vector<int> labels(2), greedy_labels(2);
  paper.reset(7, seen);
  twin.reset(7, seen_by_twin);
  sm::PlanTeacher teacher(paper.observation_model().options(), sm::GreedyOptions{});
  sm::GreedyController greedy;
  teacher.reset(3);
  greedy.reset(3);
  // The twin's plan for a robot: the index of the one-hot at the end of its observation.
  const auto twin_plan = [&](std::size_t r) -> std::optional<int> {
    const auto plan = std::span<const float>(seen_by_twin).subspan(r * twin.observation_size(),
                                                                   twin.observation_size()).last(width);
    const auto one = std::ranges::find(plan, 1.0f);
    if (one == plan.end()) return std::nullopt;
    return static_cast<int>(one - plan.begin());
  };
  std::size_t plans = 0, fallbacks = 0;
  for (bool done = false; !done;) {
    paper.action_mask(mask);
    const sm::Decision decision{paper.world(), paper.agents(), seen, paper.observation_size(), mask, width};
    teacher.act(decision, labels);
    greedy.act(decision, greedy_labels);
    for (std::size_t r = 0; r < 2; ++r) {
      if (const auto plan = twin_plan(r)) {
        REQUIRE(labels[r] == *plan);
        ++plans;
      } else {
        REQUIRE(labels[r] == greedy_labels[r]);
        ++fallbacks;
      }
    }
    done = paper.step(labels, seen, rewards).done();
    twin.step(labels, seen_by_twin, rewards);
    REQUIRE((twin.world().poses == paper.world().poses && twin.world().dynamic == paper.world().dynamic));
  }
  CHECK(paper.world().coverage() == 100.0);
  // Both kinds of label: a plan while a known uncovered cell is in reach, the planner's
  // exploration once the team has covered all it knows of.
  CHECK(plans > 0);
  CHECK(fallbacks > 0);
  // A second episode starts from the team's new map, not the last one's.
  paper.reset(8, seen);
  twin.reset(8, seen_by_twin);
  teacher.reset(4);
  paper.action_mask(mask);
  teacher.act({paper.world(), paper.agents(), seen, paper.observation_size(), mask, width}, labels);
  for (std::size_t r = 0; r < 2; ++r) {
    if (const auto plan = twin_plan(r)) CHECK(labels[r] == *plan);
  }
}

TEST_CASE("Demonstrations by the plans teacher are the same on any number of threads", "[smorphi][imitation]") {
  const auto w = worlds();
  const ppo::Actors student = fresh_student(w.front());
  const ppo::Spaces spaces = ppo::spaces_of(w.front());
  decpomdp::ThreadPool one(1), two(2);
  const auto plans = sm::TeacherKind::plans;
  const auto a = sm::demonstrate(w, sm::GreedyOptions{}, &student, 0.5, 3, 5, one, spaces, plans);
  CHECK(same(a.demonstrations, sm::demonstrate(w, sm::GreedyOptions{}, &student, 0.5, 3, 5, two, spaces, plans)
                                   .demonstrations));
  // Alone, the plans cover both maps, with other labels than the greedy planner's.
  const auto alone = sm::demonstrate(w, sm::GreedyOptions{}, nullptr, 1.0, 2, 5, one, spaces, plans);
  CHECK(alone.episodes.success_rate == 1.0);
  CHECK_FALSE(same(alone.demonstrations, sm::demonstrate(w, sm::GreedyOptions{}, nullptr, 1.0, 2, 5, one, spaces)
                                             .demonstrations));
}

TEST_CASE("DAgger teaches a student that covers far more than its untrained self", "[smorphi][imitation]") {
  const auto w = worlds();
  ppo::Actors student = fresh_student(w.front());
  decpomdp::ThreadPool pool(2);
  // Within 150 steps (the planner needs about 90 on this map).
  auto coverage = [&](const ppo::Actors& actors) {
    sm::World world = worlds(150).front();
    sm::PolicyController controller(decpomdp::train::Policy(actors), /*greedy=*/false);
    return sm::evaluate(world, controller, 4, 77).mean_coverage;
  };
  const double before = coverage(student);
  std::vector<sm::DaggerReport> reports;
  sm::DaggerOptions options;
  options.rounds = 3;
  options.episodes = 8;
  sm::dagger(w, student, options, 3, pool, [&](const sm::DaggerReport& r) { reports.push_back(r); });
  REQUIRE(reports.size() == 3);
  CHECK(reports[0].teacher_share == 1.0);
  CHECK(reports[2].teacher_share == 0.25);
  CHECK(reports[2].samples > reports[1].samples);
  CHECK(reports[2].fit.accuracy > 0.6);
  const double after = coverage(student);
  INFO("coverage before " << before << " %, after " << after << " %");
  CHECK(after > before + 20.0);
}

TEST_CASE("DAgger with replay fits each round on as many samples as the newest round holds", "[smorphi][imitation]") {
  const auto w = worlds();
  ppo::Actors student = fresh_student(w.front());
  decpomdp::ThreadPool pool(2);
  std::vector<sm::DaggerReport> reports;
  sm::DaggerOptions options;
  options.rounds = 3;
  options.episodes = 4;
  options.replay = 1;
  sm::dagger(w, student, options, 3, pool, [&](const sm::DaggerReport& r) { reports.push_back(r); });
  REQUIRE(reports.size() == 3);
  CHECK(reports[0].fit.last_epoch == reports[0].samples);  // the first round is all there is
  for (std::size_t k = 1; k < 3; ++k) {
    CHECK(reports[k].fit.samples == reports[k].samples);
    CHECK(reports[k].fit.last_epoch == reports[k].samples - reports[k - 1].samples);
  }
}

TEST_CASE("DAgger in stages gives each world in turn its share of the rounds", "[smorphi][imitation]") {
  const auto w = worlds();
  decpomdp::ThreadPool pool(2);
  auto run = [&](const std::vector<sm::World>& on, std::size_t rounds, sm::DaggerOptions::Schedule schedule) {
    ppo::Actors student = fresh_student(w.front());
    sm::DaggerOptions options;
    options.rounds = rounds;
    options.episodes = 2;
    options.schedule = schedule;
    std::vector<sm::DaggerReport> reports;
    sm::dagger(on, student, options, 3, pool, [&](const sm::DaggerReport& r) { reports.push_back(r); });
    return reports;
  };
  auto same_round = [](const sm::DaggerReport& a, const sm::DaggerReport& b) {
    return a.samples == b.samples && a.mean_steps == b.mean_steps && a.fit.loss == b.fit.loss;
  };
  const auto stages = sm::DaggerOptions::Schedule::stages;
  const auto interleaved = sm::DaggerOptions::Schedule::interleaved;
  const std::vector<sm::World> first{w[0]}, second{w[1]}, first_twice{w[0], w[0]};
  const auto staged = run(w, 2, stages);
  REQUIRE(staged.size() == 2);
  // Round 0 plays the first world alone, round 1 the second.
  CHECK(same_round(staged[0], run(first, 1, interleaved)[0]));
  CHECK_FALSE(same_round(staged[0], run(w, 1, interleaved)[0]));
  CHECK(same_round(run(std::vector<sm::World>{w[1], w[0]}, 2, stages)[0], run(second, 1, interleaved)[0]));
  const auto first_only = run(first_twice, 2, stages);
  CHECK(same_round(staged[0], first_only[0]));
  CHECK_FALSE(same_round(staged[1], first_only[1]));
}

TEST_CASE("A reconfiguration weight teaches the teacher's reconfigurations better", "[smorphi][imitation]") {
  const auto w = worlds();
  decpomdp::ThreadPool pool(2);
  const decpomdp::train::Demonstrations shown =
      sm::demonstrate(w, {}, nullptr, 1.0, 8, 21, pool, ppo::spaces_of(w.front())).demonstrations;
  // Share of the teacher's reconfigurations (actions from sm::first_reconfiguration) that the student's most
  // likely action repeats, after two rounds of DAgger with the given weight.
  auto reconfigurations_learnt = [&](double weight) {
    ppo::Actors student = fresh_student(w.front());
    sm::DaggerOptions options;
    options.rounds = 2;
    options.episodes = 8;
    options.reconfigure_weight = weight;
    sm::dagger(w, student, options, 3, pool);
    ppo::ActWorkspace ws;
    decpomdp::Rng unused{0};
    std::size_t reconfigurations = 0, repeated = 0;
    for (std::size_t i = 0; i < shown.size(); ++i) {
      if (shown.action(i) < sm::first_reconfiguration) continue;
      ++reconfigurations;
      repeated += student.act_agent(shown.agent(i), shown.observation(i), shown.mask(i), unused, true, ws) ==
                  shown.action(i);
    }
    REQUIRE(reconfigurations > 10);
    return static_cast<double>(repeated) / static_cast<double>(reconfigurations);
  };
  const double plain = reconfigurations_learnt(1.0), weighted = reconfigurations_learnt(8.0);
  INFO("reconfigurations repeated: weight 1 " << plain << ", weight 8 " << weighted);
  CHECK(weighted > plain + 0.1);
}

TEST_CASE("One student learns from teams of several sizes and acts for any of them", "[smorphi][imitation]") {
  // Worlds of 2 and 3 robots on 13x13 and 16x16 maps, the team-invariant observation.
  const auto maps = std::filesystem::path(DECPOMDP_SOURCE_DIR) / "plugins/smorphi/maps";
  std::vector<sm::World> mixed;
  for (const auto& [name, robots] : {std::pair{"validation/13_1.map", 2}, std::pair{"validation/16_1.map", 3}}) {
    sm::WorldConfig config;
    config.robots = static_cast<std::size_t>(robots);
    config.mask = sm::MaskMode::knowledge;
    config.max_steps = 300;
    config.neighbours = 2;
    mixed.push_back(sm::make_world(
        std::make_shared<const sm::MapData>(sm::load_map(maps / name), sm::ShapeSet::smorphi()), config));
  }
  REQUIRE(mixed[0].observation_size() == mixed[1].observation_size());
  const ppo::Actors student = fresh_student(mixed[1]);  // three agents, one shared network
  decpomdp::ThreadPool pool(2);
  const sm::DemonstrationRound round =
      sm::demonstrate(mixed, sm::GreedyOptions{}, &student, 0.5, 4, 5, pool, student.spaces());
  // Episodes 0 and 2 were the pair's: their samples are agents 0 and 1 only.
  std::size_t episode = 0;
  std::size_t third_robot = 0;
  for (std::size_t i = 0; i < round.demonstrations.size(); ++i) {
    if (round.demonstrations.agent(i) == 0 && round.demonstrations.starts_episode(i)) ++episode;
    if (round.demonstrations.agent(i) == 2) {
      ++third_robot;
      CHECK(episode % 2 == 0);  // counted from 1: episodes 1 and 3 of the 16x16 world
    }
  }
  CHECK(episode == 4);
  CHECK(third_robot == static_cast<std::size_t>(round.episodes.episodes[1].steps + round.episodes.episodes[3].steps));
  // A policy of the three-agent actors plays the pair's world as the actors made for a pair do.
  sm::PolicyController trio_policy(decpomdp::train::Policy(student), false);
  sm::PolicyController pair_policy(decpomdp::train::Policy(student.for_team(2)), false);
  sm::World first = mixed[0], second = mixed[0];
  const sm::EpisodeResult by_trio = sm::run_episode(first, trio_policy, 1, 2);
  const sm::EpisodeResult by_pair = sm::run_episode(second, pair_policy, 1, 2);
  CHECK(by_trio.steps == by_pair.steps);
  CHECK(by_trio.total_return == by_pair.total_return);
  // Actors tied to their team refuse the other team's world.
  decpomdp::Rng init{3};
  const ppo::Actors with_ids(student.spaces(), true, true, {.hidden = {8}}, init);
  CHECK_THROWS_WITH(sm::demonstrate(mixed, sm::GreedyOptions{}, &with_ids, 0.5, 2, 5, pool, with_ids.spaces()),
                    Catch::Contains("a world of 2 robots for a student of 3 agents"));
}
