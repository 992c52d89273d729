// smorphi replay --trace FILE [--policy POLICY | world flags]
// Plays a trace's episode again in the world it was played in (the policy's, or the one the
// world flags describe) and prints, step by step, where each robot is, the action it took
// and, with the next-step plan in the world, the action its plan named: the way to see why a
// team got stuck.
#include <cstdio>
#include <memory>
#include <span>
#include <string>

#include <decpomdp/smorphi/learning.hpp>
#include <decpomdp/smorphi/planners.hpp>
#include <decpomdp/smorphi/replay.hpp>
#include <decpomdp/smorphi/trace.hpp>
#include <decpomdp/smorphi/world.hpp>

#include "commands.hpp"

namespace smorphi_cli {
namespace {

namespace sm = decpomdp::smorphi;

struct ReplayOptions : WorldFlags {
  std::string trace;
  std::string policy;
};

// Actions 0 to 3 move, the rest are the reconfiguration slots (one for the paper's O/I set).
std::string action_name(int a) {
  static const char* const moves[] = {"up", "down", "left", "right"};
  if (a < 4) return moves[a];
  return a == 4 ? "reconfigure" : "reconfigure " + std::to_string(a - 3);
}

void run_replay(ReplayOptions o, const CLI::App& command) {
  const sm::Trace trace = sm::load_trace(o.trace);
  if (!o.policy.empty()) adopt_policy_world(decpomdp::train::Policy::load(o.policy).environment(), command, o.policy, o);
  if (command.count("--shapes") > 0 && !(o.shapes == trace.shapes)) {
    throw UsageError("--shapes: " + o.trace + " was played with the shapes " + shape_names(trace.shapes) +
                     " (leave the flag out to take the trace's)");
  }
  if (!o.policy.empty() && o.agents != trace.agents) {
    throw UsageError(o.policy + " plays a team of " + std::to_string(o.agents) + ", " + o.trace + " holds " +
                     std::to_string(trace.agents) + " robots");
  }
  if (command.count("--agents") > 0 && o.agents != trace.agents) {
    throw UsageError("--agents: " + o.trace + " holds " + std::to_string(trace.agents) + " robots, not " +
                     std::to_string(o.agents));
  }
  o.shapes = trace.shapes;
  o.agents = trace.agents;
  o.max_steps = trace.max_steps;
  auto map = std::make_shared<const sm::MapData>(sm::Grid::from_rows(trace.rows), trace.shapes);
  sm::World world = sm::make_world(map, world_config(o));
  const std::size_t size = world.observation_size();
  const std::size_t width = world.max_action_count();
  sm::replay_trace(trace, o.trace, world, [&](const sm::WorldState& s, std::span<const float> observations,
                                              const sm::TraceFrame& step) {
    std::printf("t %d:", step.t);
    for (std::size_t r = 0; r < s.robots(); ++r) {
      const sm::Pose& pose = s.poses[r];
      std::printf("%s r%zu %s (%d,%d)", r == 0 ? "" : " |", r, map->shapes().shape(pose.shape).name.c_str(),
                  pose.anchor.x, pose.anchor.y);
      if (o.next_step) {
        const auto planned = sm::observed_plan(observations.subspan(r * size, size), width);
        std::printf(" plan %s,", planned ? action_name(*planned).c_str() : "none");
      }
      std::printf(" took %s%s", action_name(step.actions[r]).c_str(), step.legal[r] ? "" : " (illegal)");
    }
    std::printf("\n");
  });
  std::printf("replayed %zu steps of %s: every step gives the trace's robots, obstacles and coverage\n",
              trace.steps.size(), o.trace.c_str());
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* c = app.add_subcommand(
      "replay",
      "Play a trace's episode again and print each robot's place, action and (with --next-step) planned action per step");
  c->add_option("--trace", o->trace, "The trace (JSON Lines, from smorphi eval --trace)")->required();
  c->add_option("--policy", o->policy,
                "The policy that played the episode: its world (observation options, mask) is the replay's");
  c->add_option("--agents", o->agents, "Number of robots (default: the trace's, which it must be)")
      ->check(CLI::Range(1, 64));
  add_world_flags(*c, *o);
  c->callback([o, c] { run_replay(*o, *c); });
}

}  // namespace smorphi_cli
