// Small Dec-POMDPs with known answers, for the learning tests. Each models
// decpomdp::Environment directly (not through Composed), and each throws if it is given an
// action an agent does not have, so a learner that ignores action counts or masks fails.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <decpomdp/concepts.hpp>
#include <decpomdp/random.hpp>
#include <decpomdp/types.hpp>

namespace tasks {

inline void check_action(int action, std::size_t count, std::size_t agent) {
  if (action < 0 || static_cast<std::size_t>(action) >= count) {
    throw std::out_of_range("task: agent " + std::to_string(agent) + " took action " + std::to_string(action) +
                            " of " + std::to_string(count));
  }
}

// Agents on a line each walk to their own goal; every step costs the team -1 (each agent
// receives the team reward) until all stand on their goals, which ends the episode. Each
// agent sees its own cell and its goal (one-hot). Moves are deterministic, so the optimal
// episode lasts max_i |cell_i - goal_i| steps and its total return (over agents) is
// -agents * that: optimal_total_return() knows it for the current episode.
struct Goals {
  int length = 7;
  int agents = 2;
  int horizon = 20;
  std::vector<int> cell, goal;
  int t = 0;
  int start_distance = 0;
  decpomdp::Rng rng{0};
  std::array<decpomdp::Metric, 1> metric{{{"success", 0.0}}};

  std::size_t num_agents() const { return static_cast<std::size_t>(agents); }
  std::size_t observation_size() const { return 2 * static_cast<std::size_t>(length); }
  std::size_t state_size() const { return num_agents() * observation_size(); }
  std::size_t action_count(std::size_t) const { return 3; }

  void reset(std::uint64_t seed, std::span<float> obs) {
    rng.reseed(seed);
    cell.resize(num_agents());
    goal.resize(num_agents());
    do {
      for (std::size_t i = 0; i < num_agents(); ++i) {
        cell[i] = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(length)));
        goal[i] = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(length)));
      }
    } while (all_home());
    t = 0;
    start_distance = 0;
    for (std::size_t i = 0; i < num_agents(); ++i) start_distance = std::max(start_distance, std::abs(cell[i] - goal[i]));
    metric[0].value = 0.0;
    observe(obs);
  }
  decpomdp::StepOutcome step(std::span<const int> actions, std::span<float> obs, std::span<float> rewards) {
    for (std::size_t i = 0; i < num_agents(); ++i) {
      check_action(actions[i], 3, i);
      cell[i] = std::clamp(cell[i] + actions[i] - 1, 0, length - 1);
    }
    ++t;
    std::fill(rewards.begin(), rewards.end(), -1.0f);
    observe(obs);
    const bool home = all_home();
    metric[0].value = home ? 1.0 : 0.0;
    return {home, !home && t >= horizon};
  }
  void state(std::span<float> out) const {
    for (std::size_t i = 0; i < num_agents(); ++i) write(i, out.subspan(i * observation_size(), observation_size()));
  }
  std::span<const decpomdp::Metric> metrics() const { return metric; }

  double optimal_total_return() const { return -static_cast<double>(agents * start_distance); }
  bool all_home() const {
    for (std::size_t i = 0; i < num_agents(); ++i) {
      if (cell[i] != goal[i]) return false;
    }
    return true;
  }
  void write(std::size_t i, std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    out[static_cast<std::size_t>(cell[i])] = 1.0f;
    out[static_cast<std::size_t>(length + goal[i])] = 1.0f;
  }
  void observe(std::span<float> obs) const {
    for (std::size_t i = 0; i < num_agents(); ++i) write(i, obs.subspan(i * observation_size(), observation_size()));
  }
};

// One-step episodes. Each agent privately sees a cue (one-hot) and is right when its action
// equals the cue. The team reward, which every agent receives, is the share of agents that
// are right plus `bonus` times the sum of all cues: a large term no action changes, driven by
// the other agents' cues, which a local critic cannot see but a centralised critic (global
// state: every cue) can. The metric "correct" is the share of right agents.
struct CueBonus {
  int agents = 4;
  int cues = 4;
  double bonus = 1.0;
  std::vector<int> cue;
  decpomdp::Rng rng{0};
  std::array<decpomdp::Metric, 1> metric{{{"correct", 0.0}}};

  std::size_t num_agents() const { return static_cast<std::size_t>(agents); }
  std::size_t observation_size() const { return static_cast<std::size_t>(cues); }
  std::size_t state_size() const { return num_agents() * observation_size(); }
  std::size_t action_count(std::size_t) const { return static_cast<std::size_t>(cues); }

  void reset(std::uint64_t seed, std::span<float> obs) {
    rng.reseed(seed);
    cue.resize(num_agents());
    for (int& c : cue) c = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(cues)));
    metric[0].value = 0.0;
    observe(obs);
  }
  decpomdp::StepOutcome step(std::span<const int> actions, std::span<float> obs, std::span<float> rewards) {
    double right = 0.0, cue_sum = 0.0;
    for (std::size_t i = 0; i < num_agents(); ++i) {
      check_action(actions[i], action_count(i), i);
      right += actions[i] == cue[i] ? 1.0 : 0.0;
      cue_sum += cue[i];
    }
    metric[0].value = right / agents;
    std::fill(rewards.begin(), rewards.end(), static_cast<float>(right / agents + bonus * cue_sum));
    observe(obs);
    return {true, false};
  }
  void state(std::span<float> out) const { observe(out); }
  std::span<const decpomdp::Metric> metrics() const { return metric; }
  void observe(std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    for (std::size_t i = 0; i < num_agents(); ++i) out[i * observation_size() + static_cast<std::size_t>(cue[i])] = 1.0f;
  }
};

// Agents with different action counts (agent i has 3 + 2i actions) and a state-dependent
// mask: each step a random non-empty subset of an agent's actions is allowed, and the agent
// sees that subset. The team is rewarded for every agent choosing its highest allowed
// action. A masked or missing action throws.
struct Picky {
  int agents = 2;
  int horizon = 10;
  std::vector<std::uint8_t> allowed;  // agents x width
  int t = 0;
  decpomdp::Rng rng{0};

  std::size_t num_agents() const { return static_cast<std::size_t>(agents); }
  std::size_t width() const { return action_count(num_agents() - 1); }
  std::size_t observation_size() const { return width(); }
  std::size_t state_size() const { return num_agents() * width(); }
  std::size_t action_count(std::size_t agent) const { return 3 + 2 * agent; }
  std::size_t max_action_count() const { return width(); }

  void reset(std::uint64_t seed, std::span<float> obs) {
    rng.reseed(seed);
    t = 0;
    draw();
    observe(obs);
  }
  decpomdp::StepOutcome step(std::span<const int> actions, std::span<float> obs, std::span<float> rewards) {
    double right = 0.0;
    for (std::size_t i = 0; i < num_agents(); ++i) {
      check_action(actions[i], action_count(i), i);
      if (allowed[i * width() + static_cast<std::size_t>(actions[i])] == 0) {
        throw std::logic_error("Picky: agent " + std::to_string(i) + " took masked action " + std::to_string(actions[i]));
      }
      int best = 0;
      for (std::size_t a = 0; a < action_count(i); ++a) {
        if (allowed[i * width() + a] != 0) best = static_cast<int>(a);
      }
      right += actions[i] == best ? 1.0 : 0.0;
    }
    std::fill(rewards.begin(), rewards.end(), static_cast<float>(right / agents));
    ++t;
    draw();
    observe(obs);
    return {false, t >= horizon};
  }
  void state(std::span<float> out) const { observe(out); }
  void action_mask(std::span<std::uint8_t> mask) const { std::copy(allowed.begin(), allowed.end(), mask.begin()); }

  void draw() {
    allowed.assign(num_agents() * width(), 0);
    for (std::size_t i = 0; i < num_agents(); ++i) {
      const std::size_t count = action_count(i);
      for (std::size_t a = 0; a < count; ++a) allowed[i * width() + a] = static_cast<std::uint8_t>(rng.uniform_int(2));
      allowed[i * width() + rng.uniform_int(count)] = 1;
    }
  }
  void observe(std::span<float> out) const {
    for (std::size_t k = 0; k < allowed.size(); ++k) out[k] = allowed[k];
  }
};

static_assert(decpomdp::Environment<Goals> && decpomdp::ReportsMetrics<Goals>);
static_assert(decpomdp::Environment<CueBonus> && decpomdp::ReportsMetrics<CueBonus>);
static_assert(decpomdp::MaskedEnvironment<Picky> && !decpomdp::ReportsMetrics<Picky>);
static_assert(!decpomdp::MaskedEnvironment<Goals>);

// A memory task. Each agent privately sees a cue (one-hot of `cues`) at the first step only;
// then `delay` steps of nothing, then a step flagged "answer now" at which the agent is right
// when its action equals its cue. The team reward at that last step is the share of right
// agents (0 before). Without memory an agent is right by chance (1 / cues); a recurrent
// policy can always be. The metric "correct" is the share of right agents.
struct Recall {
  int agents = 2;
  int cues = 3;
  int delay = 2;
  std::vector<int> cue;
  int t = 0;
  decpomdp::Rng rng{0};
  std::array<decpomdp::Metric, 1> metric{{{"correct", 0.0}}};

  std::size_t num_agents() const { return static_cast<std::size_t>(agents); }
  std::size_t observation_size() const { return static_cast<std::size_t>(cues) + 1; }
  std::size_t state_size() const { return num_agents() * observation_size(); }
  std::size_t action_count(std::size_t) const { return static_cast<std::size_t>(cues); }

  void reset(std::uint64_t seed, std::span<float> obs) {
    rng.reseed(seed);
    cue.resize(num_agents());
    for (int& c : cue) c = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(cues)));
    t = 0;
    metric[0].value = 0.0;
    observe(obs);
  }
  decpomdp::StepOutcome step(std::span<const int> actions, std::span<float> obs, std::span<float> rewards) {
    double right = 0.0;
    for (std::size_t i = 0; i < num_agents(); ++i) {
      check_action(actions[i], action_count(i), i);
      right += actions[i] == cue[i] ? 1.0 : 0.0;
    }
    const bool answer = t == delay + 1;
    if (answer) metric[0].value = right / agents;
    std::fill(rewards.begin(), rewards.end(), answer ? static_cast<float>(right / agents) : 0.0f);
    ++t;
    observe(obs);
    return {answer, false};
  }
  // The state shows the cues at every step (a centralised critic may know them).
  void state(std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    for (std::size_t i = 0; i < num_agents(); ++i) out[i * observation_size() + static_cast<std::size_t>(cue[i])] = 1.0f;
  }
  std::span<const decpomdp::Metric> metrics() const { return metric; }
  void observe(std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    for (std::size_t i = 0; i < num_agents(); ++i) {
      const std::size_t at = i * observation_size();
      if (t == 0) out[at + static_cast<std::size_t>(cue[i])] = 1.0f;
      if (t == delay + 1) out[at + static_cast<std::size_t>(cues)] = 1.0f;
    }
  }
};

// A task for a critic's memory. Each agent sees its cue (0, 1 or 2, one-hot) at the first
// step only, and the step number (one-hot) at every step; at the last step (step `delay`)
// it receives its cue as reward, whatever it does. A critic that sees only the current
// observation cannot tell the return after the first step; one that remembers can.
struct Payout {
  int agents = 2;
  int delay = 3;
  std::vector<int> cue;
  int t = 0;
  decpomdp::Rng rng{0};

  std::size_t num_agents() const { return static_cast<std::size_t>(agents); }
  std::size_t observation_size() const { return 3 + static_cast<std::size_t>(delay) + 1; }
  std::size_t state_size() const { return num_agents() * observation_size(); }
  std::size_t action_count(std::size_t) const { return 2; }

  void reset(std::uint64_t seed, std::span<float> obs) {
    rng.reseed(seed);
    cue.resize(num_agents());
    for (int& c : cue) c = static_cast<int>(rng.uniform_int(3));
    t = 0;
    observe(obs);
  }
  decpomdp::StepOutcome step(std::span<const int> actions, std::span<float> obs, std::span<float> rewards) {
    const bool last = t == delay;
    for (std::size_t i = 0; i < num_agents(); ++i) {
      check_action(actions[i], 2, i);
      rewards[i] = last ? static_cast<float>(cue[i]) : 0.0f;
    }
    ++t;
    observe(obs);
    return {last, false};
  }
  void state(std::span<float> out) const { observe(out); }
  void observe(std::span<float> out) const {
    std::fill(out.begin(), out.end(), 0.0f);
    for (std::size_t i = 0; i < num_agents(); ++i) {
      const std::size_t at = i * observation_size();
      if (t == 0) out[at + static_cast<std::size_t>(cue[i])] = 1.0f;
      out[at + 3 + static_cast<std::size_t>(std::min(t, delay))] = 1.0f;
    }
  }
};

}  // namespace tasks
