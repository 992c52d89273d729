// Smorphi world throughput: environment steps per second with uniformly random actions,
// every robot's observation and the global state built every step, on the first training
// map of each size (13, 16, 18, 20 with 2, 3, 4, 5 robots).
//
//   bench_env [--threads T] [--envs E] [--steps S] [--seed S] [--next-step] [--give-way] [--make-way]
//
// Prints one JSON object: {"threads":T,"envs":E,"runs":[{"size":13,"agents":2,
// "env_steps_per_s":...,"agent_steps_per_s":...,"agent_steps_per_cpu_s":...},...]} (wall-clock
// rates, and agent steps per second of processor time). E environments (default 8 x T) are
// stepped together by a VectorEnv on T threads for S steps each (after a warm-up).
// --next-step: the observations also hold each robot's planned action. --give-way: plans
// that give way by robot index, on shared shapes (implies --next-step). --make-way: plans that
// also make way (implies --give-way).
#include <chrono>
#include <ctime>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <decpomdp/random.hpp>
#include <decpomdp/thread_pool.hpp>
#include <decpomdp/vector_env.hpp>
#include <decpomdp/smorphi/world.hpp>

namespace sm = decpomdp::smorphi;

namespace {

struct Options {
  std::size_t threads = 1;
  std::size_t envs = 0;  // 0: 8 per thread
  std::size_t steps = 20000;
  std::uint64_t seed = 1;
  bool next_step = false;
  bool give_way = false;
  bool make_way = false;
};

std::size_t parse_count(const char* flag, const char* text) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || text[0] == '-') {
    std::fprintf(stderr, "bench_env: %s needs a whole number, got '%s'\n", flag, text);
    std::exit(2);
  }
  return static_cast<std::size_t>(v);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--next-step" || arg == "--give-way" || arg == "--make-way") {
      o.next_step = true;
      o.give_way = o.give_way || arg != "--next-step";
      o.make_way = o.make_way || arg == "--make-way";
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "bench_env: %s needs a value\n", argv[i]);
      std::exit(2);
    }
    if (arg == "--threads") {
      o.threads = parse_count("--threads", argv[++i]);
    } else if (arg == "--envs") {
      o.envs = parse_count("--envs", argv[++i]);
    } else if (arg == "--steps") {
      o.steps = parse_count("--steps", argv[++i]);
    } else if (arg == "--seed") {
      o.seed = parse_count("--seed", argv[++i]);
    } else {
      std::fprintf(stderr,
                   "bench_env: unknown option %s (use --threads, --envs, --steps, --seed, --next-step, --give-way, "
                   "--make-way)\n",
                   argv[i]);
      std::exit(2);
    }
  }
  if (o.threads == 0) o.threads = 1;
  if (o.envs == 0) o.envs = 8 * o.threads;
  if (o.steps == 0) o.steps = 1;
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  decpomdp::ThreadPool pool{o.threads};
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  const struct {
    int size;
    std::size_t agents;
  } setups[] = {{13, 2}, {16, 3}, {18, 4}, {20, 5}};
  for (const auto& setup : setups) {
    const std::string file = std::string(DECPOMDP_SOURCE_DIR) + "/plugins/smorphi/maps/train/" +
                             std::to_string(setup.size) + "_1.map";
    auto map = std::make_shared<const sm::MapData>(sm::load_map(file), sm::ShapeSet::smorphi());
    sm::WorldConfig config;
    config.robots = setup.agents;
    config.next_step = o.next_step;
    config.share_shapes = o.give_way;
    config.give_way = o.give_way;
    config.make_way = o.make_way;
    std::vector<sm::World> worlds;
    for (std::size_t e = 0; e < o.envs; ++e) worlds.push_back(sm::make_world(map, config));
    decpomdp::VectorEnvOptions vo;
    vo.write_states = true;
    vo.record_actions = false;
    decpomdp::VectorEnv vec{std::move(worlds), decpomdp::SeedTree{o.seed}, pool, vo};
    vec.reset();
    decpomdp::Rng rng{o.seed};
    std::vector<int> actions(o.envs * setup.agents);
    const auto play = [&](std::size_t steps) {
      for (std::size_t t = 0; t < steps; ++t) {
        for (int& a : actions) a = static_cast<int>(rng.uniform_int(5));
        vec.step(actions);
      }
    };
    play(o.steps / 10 + 1);  // warm-up: caches, first episodes' resets
    const std::clock_t cpu_start = std::clock();
    const auto start = std::chrono::steady_clock::now();
    play(o.steps);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    const double env_steps = static_cast<double>(o.steps * o.envs) / seconds;
    nlohmann::ordered_json run;
    run["size"] = setup.size;
    run["agents"] = setup.agents;
    run["env_steps_per_s"] = env_steps;
    run["agent_steps_per_s"] = env_steps * static_cast<double>(setup.agents);
    // Per second of processor time of all threads: on a shared, busy machine this is what
    // one core delivers, where wall-clock time also counts the waits for a core.
    run["agent_steps_per_cpu_s"] = static_cast<double>(o.steps * o.envs * setup.agents) / cpu_seconds;
    runs.push_back(std::move(run));
  }
  nlohmann::ordered_json out;
  out["threads"] = o.threads;
  out["envs"] = o.envs;
  out["next_step"] = o.next_step;
  out["give_way"] = o.give_way;
  out["make_way"] = o.make_way;
  out["runs"] = std::move(runs);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
