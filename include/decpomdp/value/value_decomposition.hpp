/// @file value_decomposition.hpp
/// @brief VDN and QMIX: cooperative Q-learning whose team value is a mix of per-agent
/// utilities (mixer.hpp), trained on whole episodes drawn from a replay buffer.
///
/// As in EPyMARL's value-based learners:
/// - one agent network for all agents (input: the agent's observation and a one-hot agent
///   id), a GRU by default (`recurrent`), its outputs the agent's utilities Q_a(tau, u);
/// - epsilon-greedy exploration over the allowed actions only, epsilon falling linearly
///   from `epsilon_start` to `epsilon_finish` over `epsilon_anneal_steps` joint steps;
/// - episodes stored whole (EpisodeReplay); a gradient step samples `batch_episodes` of
///   them, runs the agent network over each from its start, and minimises the squared TD
///   error of Q_tot, `(Q_tot(s_t, u_t) - r_t - gamma Q_tot^-(s_t+1, u*))^2`, averaged over
///   the batch's steps; with double Q-learning u* is the online network's greedy action
///   at t + 1 (allowed actions only), else the target network's; a cut-off (not
///   terminated) episode bootstraps from the state it was cut off in;
/// - target copies of the agent network and the mixer, replaced every `target_interval`
///   gradient steps; Adam with global-norm clipping.
///
/// The team reward of a step is the mean of the agents' rewards (the reward itself where
/// all agents get the same). The deployed policy (actors()) is greedy-only: each agent takes
/// its highest-utility allowed action, also where an evaluation asks for sampled actions;
/// decentralised like MAPPO's actors.
///
/// An iteration steps every environment `steps` times, adds each episode that ends to the
/// buffer (unfinished episodes carry over to the next iteration and into checkpoints), then
/// takes `updates` gradient steps once the buffer holds `batch_episodes` episodes. Nothing
/// is threaded inside an iteration, so the result never depends on the thread count.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <boost/hana.hpp>
#include <nlohmann/json.hpp>

#include "decpomdp/algorithm.hpp"
#include "decpomdp/episodes.hpp"
#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/reflect.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/value/mixer.hpp"
#include "decpomdp/value/replay.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp::value {

/// @brief Hyperparameters of VDN and QMIX (EPyMARL's defaults where it has them).
struct Config {
  std::size_t num_envs = 8;                    ///< environments stepped together
  std::size_t steps = 32;                      ///< steps per environment and iteration
  std::size_t updates = 1;                     ///< gradient steps per iteration
  std::size_t batch_episodes = 32;             ///< episodes per gradient step
  std::size_t buffer_episodes = 5000;          ///< episodes the replay buffer keeps
  double gamma = 0.99;                         ///< discount
  double learning_rate = 5e-4;                 ///< Adam step size
  double max_grad_norm = 10.0;                 ///< global gradient-norm clip (0: none)
  double epsilon_start = 1.0;                  ///< exploration rate at the start
  double epsilon_finish = 0.05;                ///< exploration rate after the annealing
  std::uint64_t epsilon_anneal_steps = 50000;  ///< joint steps over which epsilon falls
  std::size_t target_interval = 200;           ///< gradient steps between target-network copies
  bool double_q = true;                        ///< pick the next action with the online network
  std::size_t hidden = 64;                     ///< width of the agent network's hidden layer
  std::size_t recurrent = 64;                  ///< width of the agent network's GRU (0: feed-forward)
  std::size_t mixing_embed = 32;               ///< QMIX: width of the mixing layer
  std::size_t hypernet_hidden = 64;            ///< QMIX: hidden width of the weight hypernetworks
  bool mix_observations = false;               ///< QMIX: condition the mixer on the joint observation, not the global state
  /// @brief One help line per field, in field order.
  static constexpr std::array<reflect::Help, 18> help{{
      {"num_envs", "environments stepped together"},
      {"steps", "steps per environment and iteration"},
      {"updates", "gradient steps per iteration"},
      {"batch_episodes", "episodes per gradient step"},
      {"buffer_episodes", "episodes the replay buffer keeps"},
      {"gamma", "discount"},
      {"learning_rate", "Adam step size"},
      {"max_grad_norm", "global gradient-norm clip (0: none)"},
      {"epsilon_start", "exploration rate at the start"},
      {"epsilon_finish", "exploration rate after the annealing"},
      {"epsilon_anneal_steps", "joint steps over which epsilon falls"},
      {"target_interval", "gradient steps between target-network copies"},
      {"double_q", "pick the next action with the online network"},
      {"hidden", "width of the agent network's hidden layer"},
      {"recurrent", "width of the agent network's GRU (0: feed-forward)"},
      {"mixing_embed", "QMIX: width of the mixing layer"},
      {"hypernet_hidden", "QMIX: hidden width of the weight hypernetworks"},
      {"mix_observations", "QMIX: condition the mixer on the joint observation, not the global state"},
  }};
};

/// @brief What an iteration's gradient steps report (means over them; zeros but epsilon
/// and buffer before the buffer holds a batch).
struct Update {
  double loss = 0.0;       ///< mean squared TD error
  double q_taken = 0.0;    ///< mean Q_tot of the taken joint actions
  double target = 0.0;     ///< mean TD target
  double grad_norm = 0.0;  ///< gradient norm before clipping
  double epsilon = 0.0;    ///< exploration rate at the iteration's end
  double buffer = 0.0;     ///< episodes in the replay buffer
  /// @brief One help line per field, in field order.
  static constexpr std::array<reflect::Help, 6> help{{
      {"loss", "mean squared TD error"},
      {"q_taken", "mean Q_tot of the taken joint actions"},
      {"target", "mean TD target"},
      {"grad_norm", "gradient norm before clipping"},
      {"epsilon", "exploration rate"},
      {"buffer", "episodes in the replay buffer"},
  }};
};

}  // namespace decpomdp::value

/// @cond ADAPTATION
BOOST_HANA_ADAPT_STRUCT(decpomdp::value::Config, num_envs, steps, updates, batch_episodes, buffer_episodes, gamma,
                        learning_rate, max_grad_norm, epsilon_start, epsilon_finish, epsilon_anneal_steps,
                        target_interval, double_q, hidden, recurrent, mixing_embed, hypernet_hidden,
                        mix_observations);
BOOST_HANA_ADAPT_STRUCT(decpomdp::value::Update, loss, q_taken, target, grad_norm, epsilon, buffer);
/// @endcond

namespace decpomdp::value {
static_assert(reflect::help_matches<Config>(), "Config::help must list every field once, in order");
static_assert(reflect::help_matches<Update>(), "Update::help must list every field once, in order");
}  // namespace decpomdp::value

namespace decpomdp::value {

/// @brief The learner's parameters: the agent network (as deployable actors) and the mixer.
struct Networks {
  ppo::Actors agents;   ///< the shared agent network; outputs are utilities
  Mixer<float> mixer;   ///< VDN's sum or QMIX's mixing network
};

/// @brief VDN or QMIX (see the file's description).
/// @tparam M The mixing.
template <Mixing M>
class ValueDecomposition {
 public:
  using config_type = Config;  ///< hyperparameters
  using update_type = Update;  ///< what an iteration reports

  /// @brief The algorithm's name.
  /// @return "vdn" or "qmix".
  [[nodiscard]] static constexpr std::string_view name() noexcept { return to_string(M); }

  /// @brief A fresh learner.
  /// @param spaces The environment's spaces.
  /// @param config The hyperparameters.
  /// @param seed The run seed (weights, exploration and replay sampling).
  /// @param threads Unused (an iteration is not threaded).
  /// @throws std::invalid_argument for a bad config, or QMIX without a global state.
  ValueDecomposition(ppo::Spaces spaces, Config config, std::uint64_t seed, [[maybe_unused]] std::size_t threads)
      : config_(checked(config)), seed_(seed), online_(make_networks(spaces, config, seed)), target_(online_),
        shape_{spaces.agents, spaces.observation_size, spaces.state_size, spaces.action_width},
        replay_(config.buffer_episodes, shape_),
        exploration_(SeedTree{seed}.stream(Stream::sampling).rng()),
        replay_rng_(SeedTree{seed}.stream(Stream::shuffling).rng()) {
    agent_adam_ = nn::AdamState<float>(online_.agents.net(0).parameters.size());
    for (const auto& net : online_.mixer.nets) mixer_adam_.emplace_back(net.parameters.size());
  }

  /// @brief One iteration: collect, store finished episodes, learn.
  /// @tparam Env The environment type.
  /// @param envs The training environments (global states written).
  /// @param stop Polled before every step; when true, nothing is reported.
  /// @return The iteration's report, or nothing if stopped.
  template <class Env>
  std::optional<IterationReportOf<Update>> iterate(VectorEnv<Env>& envs, ThreadPool& /*pool*/,
                                                  const std::function<bool()>& stop) {
    if (envs.states().empty() && shape_.state > 0) {
      throw std::logic_error(std::string(name()) + ": the environments must write global states");
    }
    EpisodeAccumulator finished;
    const std::size_t count = envs.num_envs();
    if (running_.size() != count) {
      running_.assign(count, Episode{});
      for (std::size_t e = 0; e < count; ++e) append_frame(envs, e, false);
    }
    for (std::size_t t = 0; t < config_.steps; ++t) {
      if (stop && stop()) return std::nullopt;
      choose(envs);
      envs.step(actions_);
      counters_.timesteps += count;
      for (std::size_t e = 0; e < count; ++e) {
        record_step(envs, e);
        if (!envs.outcomes()[e].done()) continue;
        finished.add(envs.episode(e));
        replay_.add(std::move(running_[e]));
        running_[e].clear();
        append_frame(envs, e, false);
        if (!act_.starting.empty()) {  // recurrent: the next step starts from a zero state
          for (std::size_t a = 0; a < shape_.agents; ++a) act_.starting[e * shape_.agents + a] = 1;
        }
      }
    }
    Update update;
    std::size_t steps = 0;
    if (replay_.size() >= config_.batch_episodes) {
      for (; steps < config_.updates; ++steps) {
        const Update one = learn();
        update.loss += one.loss;
        update.q_taken += one.q_taken;
        update.target += one.target;
        update.grad_norm += one.grad_norm;
      }
    }
    if (steps > 0) {
      const double n = static_cast<double>(steps);
      update.loss /= n;
      update.q_taken /= n;
      update.target /= n;
      update.grad_norm /= n;
    }
    update.epsilon = epsilon();
    update.buffer = static_cast<double>(replay_.size());
    ++counters_.iterations;
    const EpisodeStats training = finished.stats();
    counters_.episodes += training.episodes;
    IterationReportOf<Update> report;
    report.iteration = counters_.iterations;
    report.timesteps = counters_.timesteps;
    report.episodes = counters_.episodes;
    report.training = training;
    report.update = update;
    return report;
  }

  /// @brief Iterations run.
  /// @return The count.
  [[nodiscard]] std::uint64_t iterations() const noexcept { return counters_.iterations; }
  /// @brief Joint steps taken (all environments).
  /// @return The count.
  [[nodiscard]] std::uint64_t timesteps() const noexcept { return counters_.timesteps; }
  /// @brief Episodes finished.
  /// @return The count.
  [[nodiscard]] std::uint64_t episodes() const noexcept { return counters_.episodes; }
  /// @brief Gradient steps taken.
  /// @return The count.
  [[nodiscard]] std::uint64_t gradient_steps() const noexcept { return counters_.gradient_steps; }
  /// @brief The greedy decentralised policy: the agent network's utilities.
  /// @return The actors.
  [[nodiscard]] const ppo::Actors& actors() const noexcept { return online_.agents; }
  /// @brief The online networks.
  /// @return The agent network and the mixer.
  [[nodiscard]] const Networks& networks() const noexcept { return online_; }
  /// @brief The replay buffer.
  /// @return The episodes held.
  [[nodiscard]] const EpisodeReplay& replay() const noexcept { return replay_; }
  /// @brief The exploration rate now.
  /// @return epsilon in [0, 1].
  [[nodiscard]] double epsilon() const noexcept {
    const double done = config_.epsilon_anneal_steps == 0
                            ? 1.0
                            : std::min(1.0, static_cast<double>(counters_.timesteps) /
                                                static_cast<double>(config_.epsilon_anneal_steps));
    return config_.epsilon_start + (config_.epsilon_finish - config_.epsilon_start) * done;
  }

  /// @brief Writes everything that decides what happens next: networks and targets, Adam
  /// moments, the replay buffer, the unfinished episodes, the agents' recurrent state,
  /// both generators and the counters.
  /// @param archive The archive.
  void write_state(nn::Archive& archive) const {
    archive.put_text("meta", meta().dump());
    online_.agents.save(archive);
    nn::save(archive, "target/agent", target_.agents.net(0));
    nn::save(archive, "adam/agent", agent_adam_);
    for (std::size_t k = 0; k < online_.mixer.nets.size(); ++k) {
      nn::save(archive, "mixer/" + std::to_string(k), online_.mixer.nets[k]);
      nn::save(archive, "target/mixer/" + std::to_string(k), target_.mixer.nets[k]);
      nn::save(archive, "adam/mixer/" + std::to_string(k), mixer_adam_[k]);
    }
    replay_.save(archive, "replay");
    EpisodeReplay::save_episodes(archive, "running", running_, 0);
    archive.put<float>("memory/agent", std::span<const float>(act_.memory.data(), static_cast<std::size_t>(act_.memory.size())));
    archive.put<std::uint64_t>("memory/shape", std::vector<std::uint64_t>{static_cast<std::uint64_t>(act_.memory.rows()),
                                                                            static_cast<std::uint64_t>(act_.memory.cols())});
    archive.put<std::uint8_t>("memory/starting", act_.starting);
    archive.put<std::uint64_t>("rng/exploration", std::span<const std::uint64_t>(exploration_.state()));
    archive.put<std::uint64_t>("rng/replay", std::span<const std::uint64_t>(replay_rng_.state()));
    archive.put<std::uint64_t>("counters", std::vector<std::uint64_t>{counters_.iterations, counters_.timesteps,
                                                                       counters_.episodes, counters_.gradient_steps});
  }

  /// @brief Reads a state written by write_state().
  /// @param archive The archive.
  /// @throws std::runtime_error naming the archive if it holds another algorithm, config or
  /// seed, or parts that do not fit.
  void read_state(const nn::Archive& archive) {
    if (!written_by_this(archive)) archive.fail("was written by another algorithm, config or seed");
    Networks online{ppo::Actors::load(archive), online_.mixer};
    Networks target = online;
    nn::load_into(archive, "target/agent", target.agents.net(0));
    nn::AdamState<float> agent_adam = agent_adam_;
    nn::load_into(archive, "adam/agent", agent_adam);
    std::vector<nn::AdamState<float>> mixer_adam = mixer_adam_;
    for (std::size_t k = 0; k < online.mixer.nets.size(); ++k) {
      nn::load_into(archive, "mixer/" + std::to_string(k), online.mixer.nets[k]);
      nn::load_into(archive, "target/mixer/" + std::to_string(k), target.mixer.nets[k]);
      nn::load_into(archive, "adam/mixer/" + std::to_string(k), mixer_adam[k]);
    }
    EpisodeReplay replay(config_.buffer_episodes, shape_);
    replay.load(archive, "replay");
    std::size_t unused = 0;
    std::vector<Episode> running = EpisodeReplay::load_episodes(archive, "running", shape_, &unused);
    const auto shape = archive.get<std::uint64_t>("memory/shape");
    const auto memory = archive.get<float>("memory/agent");
    const auto starting = archive.get<std::uint8_t>("memory/starting");
    if (shape.size() != 2 || memory.size() != shape[0] * shape[1]) archive.fail("section 'memory/agent' does not fit its shape");
    // A recurrent agent network that has acted keeps its state per row.
    if (shape[0] > 0 && (shape[0] != online.agents.recurrent() || starting.size() != shape[1])) {
      archive.fail("section 'memory/agent' does not fit the agent network");
    }
    const auto counters = archive.get<std::uint64_t>("counters");
    if (counters.size() != 4) archive.fail("section 'counters' holds " + std::to_string(counters.size()) + " values, expected 4");
    std::array<std::uint64_t, 4> exploration{}, replay_rng{};
    archive.get_into<std::uint64_t>("rng/exploration", std::span<std::uint64_t>(exploration));
    archive.get_into<std::uint64_t>("rng/replay", std::span<std::uint64_t>(replay_rng));

    online_ = std::move(online);
    target_ = std::move(target);
    agent_adam_ = std::move(agent_adam);
    mixer_adam_ = std::move(mixer_adam);
    replay_ = std::move(replay);
    running_ = std::move(running);
    act_ = ppo::ActWorkspace{};
    if (shape[0] > 0) {
      online_.agents.reserve(act_, static_cast<std::size_t>(shape[1]));
      act_.memory = Eigen::Map<const nn::Matrix<float>>(memory.data(), static_cast<Eigen::Index>(shape[0]),
                                                        static_cast<Eigen::Index>(shape[1]));
      act_.starting = starting;
    }
    exploration_.set_state(exploration);
    replay_rng_.set_state(replay_rng);
    counters_ = {counters[0], counters[1], counters[2], counters[3]};
  }

 private:
  struct Counters {
    std::uint64_t iterations = 0, timesteps = 0, episodes = 0, gradient_steps = 0;
  };

  static Config checked(const Config& c) {
    const auto fail = [](const std::string& what) { throw std::invalid_argument(std::string(name()) + ": " + what); };
    if (c.num_envs == 0 || c.steps == 0 || c.batch_episodes == 0 || c.buffer_episodes == 0 || c.target_interval == 0 ||
        c.hidden == 0) {
      fail("num_envs, steps, batch_episodes, buffer_episodes, target_interval and hidden must be positive");
    }
    if (!(c.gamma >= 0.0 && c.gamma <= 1.0)) fail("gamma must be in [0, 1]");
    if (!(c.epsilon_start >= 0.0 && c.epsilon_start <= 1.0 && c.epsilon_finish >= 0.0 && c.epsilon_finish <= 1.0)) {
      fail("epsilon_start and epsilon_finish must be in [0, 1]");
    }
    if (!(c.learning_rate > 0.0)) fail("learning_rate must be positive");
    return c;
  }

  static Networks make_networks(const ppo::Spaces& spaces, const Config& c, std::uint64_t seed) {
    Rng init = SeedTree{seed}.stream(Stream::initialisation).rng();
    nn::MlpSpec hidden;
    hidden.hidden = {c.hidden};
    hidden.activation = nn::Activation::relu;
    hidden.recurrent = c.recurrent;
    ppo::Actors agents(spaces, /*share_parameters=*/true, /*agent_id=*/true, hidden, init);
    agents.set_greedy_only(true);
    MixerSpec mixer{M, spaces.agents, mixer_input_size(spaces, c), c.mixing_embed, c.hypernet_hidden};
    return {std::move(agents), make_mixer<float>(mixer, init)};
  }

  // What the mixer is conditioned on: the global state, or with mix_observations every
  // agent's observation of the same frame (what the team could share; no hidden state).
  static std::size_t mixer_input_size(const ppo::Spaces& spaces, const Config& c) {
    return c.mix_observations ? spaces.agents * spaces.observation_size : spaces.state_size;
  }

  // The mixer's input at frame t of an episode: the global state, or every agent's
  // observation (mix_observations).
  Eigen::Map<const nn::Vector<float>> mixer_input(const Episode& ep, std::size_t t) const {
    const std::size_t width = online_.mixer.spec.state_size;
    const float* frame = (config_.mix_observations ? ep.observations.data() : ep.states.data()) + t * width;
    return {frame, static_cast<Eigen::Index>(width)};
  }

  nlohmann::json meta() const {
    return {{"algorithm", name()}, {"config", reflect::to_json(config_)}, {"seed", seed_}};
  }

  // Whether an archive's meta is this learner's; a config field added since the archive was
  // written takes its default there (the behaviour it was written with).
  bool written_by_this(const nn::Archive& archive) const {
    try {
      nlohmann::json stored = nlohmann::json::parse(archive.text("meta"));
      Config config;
      reflect::from_json(stored.at("config"), config, archive.source() + " config");
      stored["config"] = reflect::to_json(config);
      return stored == meta();
    } catch (const nlohmann::json::exception&) {
      return false;
    } catch (const std::invalid_argument&) {
      return false;
    }
  }

  // Appends the current frame of environment e (or, at an episode's end, the final one) to
  // its unfinished episode.
  template <class Env>
  void append_frame(const VectorEnv<Env>& envs, std::size_t e, bool final) {
    Episode& ep = running_[e];
    const std::size_t obs = shape_.agents * shape_.observation, width = shape_.agents * shape_.actions;
    const auto observations = (final ? envs.final_observations() : envs.observations()).subspan(e * obs, obs);
    ep.observations.insert(ep.observations.end(), observations.begin(), observations.end());
    const auto states = (final ? envs.final_states() : envs.states()).subspan(e * shape_.state, shape_.state);
    ep.states.insert(ep.states.end(), states.begin(), states.end());
    if (final) {
      ep.masks.insert(ep.masks.end(), width, std::uint8_t{1});  // no mask is known after the end
    } else {
      const auto masks = envs.action_masks().subspan(e * width, width);
      ep.masks.insert(ep.masks.end(), masks.begin(), masks.end());
    }
  }

  // The step just taken by environment e: its joint action, team reward and next frame.
  template <class Env>
  void record_step(const VectorEnv<Env>& envs, std::size_t e) {
    Episode& ep = running_[e];
    const std::size_t n = shape_.agents;
    double reward = 0.0;
    for (std::size_t a = 0; a < n; ++a) {
      ep.actions.push_back(actions_[e * n + a]);
      reward += envs.rewards()[e * n + a];
    }
    ep.rewards.push_back(static_cast<float>(reward / static_cast<double>(n)));
    const StepOutcome outcome = envs.outcomes()[e];
    append_frame(envs, e, /*final=*/outcome.done());
    ep.terminated = outcome.terminated;
  }

  // Epsilon-greedy joint actions for every environment: the greedy allowed action, or with
  // probability epsilon a uniformly drawn allowed one.
  template <class Env>
  void choose(const VectorEnv<Env>& envs) {
    const std::size_t rows = envs.num_envs() * shape_.agents, width = shape_.actions;
    actions_.resize(rows);
    online_.agents.act(envs.observations(), envs.action_masks(), actions_, exploration_, /*greedy=*/true, act_);
    const double eps = epsilon();
    mask_.resize(width);
    for (std::size_t r = 0; r < rows; ++r) {
      if (!(exploration_.uniform01() < eps)) continue;
      online_.agents.effective_mask(r % shape_.agents, envs.action_masks().subspan(r * width, width), mask_);
      const auto allowed = static_cast<std::uint64_t>(std::count(mask_.begin(), mask_.end(), std::uint8_t{1}));
      std::uint64_t pick = exploration_.uniform_int(allowed);
      for (std::size_t i = 0; i < width; ++i) {
        if (mask_[i] != 0 && pick-- == 0) {
          actions_[r] = static_cast<int>(i);
          break;
        }
      }
    }
  }

  // Runs an agent network over the batch's sequences (columns time-major: t * S + s).
  Eigen::Ref<const nn::Matrix<float>> utilities(const nn::Mlp<float>& net, std::size_t sequences,
                                                nn::MlpWorkspace<float>& ws) {
    const auto columns = batch_inputs_.cols();
    if (ws.capacity < columns) ws.resize(net.spec, static_cast<std::size_t>(columns));
    if (net.spec.recurrent == 0) return nn::forward(net, batch_inputs_, ws);
    const nn::Matrix<float> initial =
        nn::Matrix<float>::Zero(static_cast<Eigen::Index>(net.spec.recurrent), static_cast<Eigen::Index>(sequences));
    return nn::forward(net, batch_inputs_, ws, initial, batch_starts_);
  }

  // One gradient step on a sampled batch of episodes.
  Update learn() {
    const std::size_t n = shape_.agents, width = shape_.actions;
    const std::vector<std::size_t> picked = replay_.sample(config_.batch_episodes, replay_rng_);
    std::size_t longest = 0, samples = 0;
    for (std::size_t i : picked) {
      longest = std::max(longest, replay_[i].length());
      samples += replay_[i].length();
    }
    const std::size_t sequences = picked.size() * n, frames = longest + 1;
    const auto column = [&](std::size_t t, std::size_t b, std::size_t a) {
      return static_cast<Eigen::Index>(t * sequences + b * n + a);
    };
    // Inputs of every agent at every frame (frames past an episode's end stay zero).
    const ppo::Actors& agents = online_.agents;
    batch_inputs_.setZero(static_cast<Eigen::Index>(agents.input_size()), static_cast<Eigen::Index>(frames * sequences));
    batch_starts_.assign(frames * sequences, 0);
    std::fill(batch_starts_.begin(), batch_starts_.begin() + static_cast<std::ptrdiff_t>(sequences), std::uint8_t{1});
    for (std::size_t b = 0; b < picked.size(); ++b) {
      const Episode& ep = replay_[picked[b]];
      for (std::size_t t = 0; t <= ep.length(); ++t) {
        for (std::size_t a = 0; a < n; ++a) {
          const std::span<const float> obs(ep.observations.data() + (t * n + a) * shape_.observation, shape_.observation);
          agents.write_input(obs, a, batch_inputs_.col(column(t, b, a)).data());
        }
      }
    }
    const nn::Matrix<float> online_q = utilities(agents.net(0), sequences, online_ws_);
    const auto target_q = utilities(target_.agents.net(0), sequences, target_ws_);

    // Per sample (a step t < T of an episode): the taken utilities and state, the next
    // step's target utilities and state, the reward and whether to bootstrap.
    const auto k_count = static_cast<Eigen::Index>(samples);
    taken_.resize(static_cast<Eigen::Index>(n), k_count);
    next_.resize(static_cast<Eigen::Index>(n), k_count);
    // What the mixer is conditioned on, per sample (QMIX; VDN's sum reads nothing).
    const std::size_t mixer_rows = M == Mixing::qmix ? online_.mixer.spec.state_size : 0;
    states_.setZero(static_cast<Eigen::Index>(std::max<std::size_t>(mixer_rows, 1)), k_count);
    next_states_.setZero(states_.rows(), k_count);
    std::vector<float> rewards(samples), bootstrap(samples);
    std::vector<Eigen::Index> taken_rows(samples * n);
    std::vector<Eigen::Index> columns(samples * n);
    mask_.resize(width);
    Eigen::Index k = 0;
    for (std::size_t b = 0; b < picked.size(); ++b) {
      const Episode& ep = replay_[picked[b]];
      for (std::size_t t = 0; t < ep.length(); ++t, ++k) {
        for (std::size_t a = 0; a < n; ++a) {
          const auto col = column(t, b, a), next_col = column(t + 1, b, a);
          const auto action = static_cast<Eigen::Index>(ep.actions[t * n + a]);
          taken_(static_cast<Eigen::Index>(a), k) = online_q(action, col);
          taken_rows[static_cast<std::size_t>(k) * n + a] = action;
          columns[static_cast<std::size_t>(k) * n + a] = col;
          agents.effective_mask(a, std::span<const std::uint8_t>(ep.masks).subspan(((t + 1) * n + a) * width, width), mask_);
          const float* chooser = config_.double_q ? online_q.col(next_col).data() : target_q.col(next_col).data();
          const int best = nn::greedy<float>(std::span<const float>(chooser, width), mask_);
          next_(static_cast<Eigen::Index>(a), k) = target_q(best, next_col);
        }
        if (mixer_rows > 0) {
          states_.col(k) = mixer_input(ep, t);
          next_states_.col(k) = mixer_input(ep, t + 1);
        }
        rewards[static_cast<std::size_t>(k)] = ep.rewards[t];
        bootstrap[static_cast<std::size_t>(k)] = ep.terminated && t + 1 == ep.length() ? 0.0f : 1.0f;
      }
    }
    nn::Vector<float> q_total, next_total;
    mix(target_.mixer, next_, next_states_, target_mix_ws_, next_total);
    mix(online_.mixer, taken_, states_, mix_ws_, q_total);

    Update u;
    nn::Vector<float> d_total(k_count);
    const auto gamma = static_cast<float>(config_.gamma);
    for (Eigen::Index j = 0; j < k_count; ++j) {
      const float y = rewards[static_cast<std::size_t>(j)] + gamma * bootstrap[static_cast<std::size_t>(j)] * next_total[j];
      const float error = q_total[j] - y;
      u.loss += static_cast<double>(error) * error;
      u.q_taken += q_total[j];
      u.target += y;
      d_total[j] = 2.0f * error / static_cast<float>(k_count);
    }
    u.loss /= static_cast<double>(k_count);
    u.q_taken /= static_cast<double>(k_count);
    u.target /= static_cast<double>(k_count);

    std::vector<nn::Vector<float>> mixer_grads;
    mix_backward(online_.mixer, taken_, states_, d_total, mix_ws_, mixer_grads);
    nn::Mlp<float>& net = online_.agents.net(0);
    // online_ws_ still holds the online pass (the target pass has its own workspace).
    auto d_q = nn::output_gradient(online_ws_);
    d_q.setZero();
    for (std::size_t i = 0; i < samples * n; ++i) {
      d_q(taken_rows[i], columns[i]) = mix_ws_.agent_gradient(static_cast<Eigen::Index>(i % n), static_cast<Eigen::Index>(i / n));
    }
    nn::Vector<float> agent_grad = nn::Vector<float>::Zero(net.parameters.size());
    nn::backward(net, batch_inputs_, online_ws_, agent_grad);

    // One clip over all parameters together.
    double squares = nn::global_norm(agent_grad);
    squares *= squares;
    for (const auto& g : mixer_grads) {
      const double norm = nn::global_norm(g);
      squares += norm * norm;
    }
    u.grad_norm = std::sqrt(squares);
    if (config_.max_grad_norm > 0.0 && u.grad_norm > config_.max_grad_norm) {
      const auto scale = static_cast<float>(config_.max_grad_norm / (u.grad_norm + 1e-6));
      agent_grad *= scale;
      for (auto& g : mixer_grads) g *= scale;
    }
    const nn::AdamConfig adam{config_.learning_rate};
    nn::adam_step(adam, agent_adam_, net.parameters, agent_grad);
    for (std::size_t m = 0; m < mixer_grads.size(); ++m) {
      nn::adam_step(adam, mixer_adam_[m], online_.mixer.nets[m].parameters, mixer_grads[m]);
    }
    ++counters_.gradient_steps;
    if (counters_.gradient_steps % config_.target_interval == 0) target_ = online_;
    return u;
  }

  Config config_;
  std::uint64_t seed_;
  Networks online_, target_;
  nn::AdamState<float> agent_adam_;
  std::vector<nn::AdamState<float>> mixer_adam_;
  StepShape shape_;
  EpisodeReplay replay_;
  std::vector<Episode> running_;  // each environment's unfinished episode
  ppo::ActWorkspace act_;         // acting buffers and the agents' recurrent state per row
  Rng exploration_, replay_rng_;
  Counters counters_;
  // Scratch of the last gradient step.
  std::vector<int> actions_;
  std::vector<std::uint8_t> mask_;
  nn::Matrix<float> batch_inputs_, taken_, next_, states_, next_states_;
  std::vector<std::uint8_t> batch_starts_;
  nn::MlpWorkspace<float> online_ws_, target_ws_;
  MixerWorkspace<float> mix_ws_, target_mix_ws_;
};

}  // namespace decpomdp::value

namespace decpomdp {

/// @brief VDN (Sunehag et al. 2018): the team value is the sum of the agents' utilities.
using VDN = value::ValueDecomposition<value::Mixing::vdn>;

/// @brief QMIX (Rashid et al. 2018): a monotonic mixing network conditioned on the global state.
using QMIX = value::ValueDecomposition<value::Mixing::qmix>;

}  // namespace decpomdp
