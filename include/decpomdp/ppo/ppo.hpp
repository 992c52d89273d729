/// @file ppo.hpp
/// @brief The one PPO core behind MAPPO and IPPO: batched rollouts over a VectorEnv,
/// GAE, value normalisation, the clipped surrogate and value losses, separate actor and
/// critic optimisers, epochs of shuffled minibatches; the critic's input is a type.
///
/// Determinism: a run is a function of its seed alone, for any thread count. Inference
/// runs in fixed chunks of `PPO::chunk` columns and each minibatch's gradient is the sum,
/// in a fixed order, of fixed shards of `PPO::chunk` samples; threads only decide who
/// computes which chunk. Every random draw comes from the run's SeedTree streams.
///
/// A recurrent actor or critic (`Config::recurrent`, `Config::critic_recurrent`: recurrent
/// MAPPO / IPPO) keeps a GRU state per agent and environment across steps and iterations
/// (reset where an episode starts, and saved with the learner's state). The rollout records
/// the state entering every step; an update trains on sequences of `recurrent_chunk` steps,
/// each started from its recorded state, with backpropagation through time inside the
/// sequence (truncated BPTT). A shard holds whole sequences, so the determinism above is kept.
///
/// Spread over processes (spread_over(), distributed/group.hpp), each process evaluates its
/// block of each step's inference chunks and computes its block of each minibatch's shards,
/// and every process receives all results; sampling, GAE and the optimiser steps run on
/// every process alike. So the determinism above holds for any split over processes too.
#pragma once

#include <algorithm>
#include <chrono>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/concepts.hpp"
#include "decpomdp/distributed/group.hpp"
#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/collect.hpp"
#include "decpomdp/ppo/config.hpp"
#include "decpomdp/ppo/critic.hpp"
#include "decpomdp/ppo/learner_state.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/ppo/stats.hpp"
#include "decpomdp/ppo/update.hpp"
#include "decpomdp/ppo/value_norm.hpp"
#include "decpomdp/ppo/workspace.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/reflect.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/vector_env.hpp"
#include "decpomdp/version.hpp"

namespace decpomdp::ppo {

/// @brief @p config with the actor network of @p actors: its hidden layers, activation, input
/// LayerNorm, GRU width, encoder, policy gain, sharing and agent id (the critic, whose layers
/// `hidden_sizes` sets too, follows), so that a learner of it can start from them
/// (PPO::set_actors, train::Trainer::start_from). The training settings stay @p config's.
/// @param config The settings to change.
/// @param actors The actors (every group of them has one network shape).
/// @return The settings.
[[nodiscard]] inline Config with_network_of(Config config, const Actors& actors) {
  const nn::MlpSpec& spec = actors.net(0).spec;
  config.hidden_sizes = spec.hidden;
  config.activation = spec.activation;
  config.input_norm = spec.input_norm;
  config.recurrent = spec.recurrent;
  config.conv_filters = spec.conv.filters;
  config.conv_kernel = spec.conv.kernel;
  config.conv_planes = spec.conv.enabled() ? std::vector{spec.conv.channels, spec.conv.height, spec.conv.width}
                                           : std::vector<std::size_t>{};
  config.policy_gain = spec.output_gain;
  config.share_parameters = actors.share_parameters();
  config.agent_id = actors.agent_id();
  return config;
}

/// @brief Proximal policy optimisation for cooperative Dec-POMDPs, with a decentralised
/// (parameter-shared or per-agent) actor and a critic whose input is @p Critic.
///
/// `PPO<CentralisedCritic>` is MAPPO and `PPO<LocalCritic>` is IPPO (see mappo.hpp and
/// ippo.hpp). It models decpomdp::Algorithm (algorithm.hpp), which is what train::Trainer
/// uses for rollouts, logging, checkpoints and deployment; train() and act() run it
/// without a Trainer. Its data are the spaces, the config, the seed, the LearnerState
/// (learner_state.hpp: networks, optimiser moments, generators, counters; what checkpoints
/// hold) and the Workspace (workspace.hpp: the buffers an iteration reuses); an iteration
/// is the free functions ppo::collect() (collect.hpp) and ppo::update() (update.hpp) on them.
///
/// @code
/// auto env = ring::make_env(3);
/// decpomdp::MAPPO mappo(env, decpomdp::ppo::Config{}, /*seed=*/1);
/// decpomdp::ppo::Callbacks callbacks;
/// mappo.train(env, decpomdp::Budget{100000}, callbacks);
/// mappo.act(observations, actions, rng, /*greedy=*/true);
/// @endcode
/// @tparam Critic A CriticInput.
template <CriticInput Critic>
class PPO {
 public:
  using critic_input_type = Critic;  ///< what the critic sees
  using config_type = Config;        ///< the hyperparameters
  using update_type = UpdateStats;   ///< what an update reports
  using callbacks_type = Callbacks;  ///< what train() reports to

  /// @brief Columns per inference chunk and samples per gradient shard.
  static constexpr std::size_t chunk = ppo::chunk;

  /// @brief The algorithm's name ("mappo" or "ippo").
  /// @return The critic input's name.
  [[nodiscard]] static constexpr std::string_view name() noexcept { return Critic::name; }

  /// @brief A learner with freshly initialised networks.
  /// @param spaces The environment's spaces.
  /// @param config The hyperparameters (validated).
  /// @param seed The run seed: initialisation, sampling, shuffling and (in train()) the
  /// environments' episode seeds all branch from it.
  /// @param threads Threads train() uses (0 = one per hardware thread).
  PPO(Spaces spaces, Config config, std::uint64_t seed, std::size_t threads = 1)
      : spaces_((spaces.validate(), std::move(spaces))),
        config_((validate(config), std::move(config))),
        seed_(seed),
        threads_(threads),
        state_(make_actors(spaces_, config_, seed_)) {
    const SeedTree root{seed_};
    Rng init = root.stream(Stream::initialisation).child("critic").rng();
    nn::MlpSpec critic_spec = network_spec(config_, Critic::input_size(spaces_, config_), 1, 1.0);
    critic_spec.recurrent = config_.critic_recurrent;
    for (std::size_t g = 0; g < groups(); ++g) {
      state_.critics.push_back(nn::make_mlp<float>(critic_spec, init));
      state_.actor_adam.emplace_back(state_.actors.net(g).parameters.size());
      state_.critic_adam.emplace_back(state_.critics.back().parameters.size());
    }
    state_.value_norm.resize(groups());
    reset_memory();
    state_.sampling = root.stream(Stream::sampling).rng();
    state_.shuffling = root.stream(Stream::shuffling).rng();
  }

  /// @brief A learner for an environment's spaces.
  /// @tparam E An Environment.
  /// @param env The environment (only its sizes are read).
  /// @param config The hyperparameters.
  /// @param seed The run seed.
  /// @param threads Threads train() uses.
  template <Environment E>
  PPO(const E& env, Config config, std::uint64_t seed, std::size_t threads = 1)
      : PPO(spaces_of(env), std::move(config), seed, threads) {}

  /// @brief The spaces.
  /// @return The spaces it was built for.
  [[nodiscard]] const Spaces& spaces() const noexcept { return spaces_; }
  /// @brief The hyperparameters.
  /// @return The config.
  [[nodiscard]] const Config& config() const noexcept { return config_; }
  /// @brief The run seed.
  /// @return The seed.
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }
  /// @brief The number of actor (and critic) networks.
  /// @return 1 with parameter sharing, else the agent count.
  [[nodiscard]] std::size_t groups() const noexcept { return config_.share_parameters ? 1 : spaces_.agents; }
  /// @brief The actors (the deployable policy).
  /// @return A const reference.
  [[nodiscard]] const Actors& actors() const noexcept { return state_.actors; }
  /// @brief Replaces the actors' parameters, for example with a policy learned by imitation
  /// before reinforcement learning starts (the actor optimiser starts afresh).
  /// @param actors Actors of the same spaces, sharing and network shapes.
  /// @throws std::invalid_argument if they differ in any of these.
  void set_actors(const Actors& actors) {
    bool same = actors.spaces() == spaces_ && actors.groups() == state_.actors.groups() &&
                actors.agent_id() == state_.actors.agent_id();
    for (std::size_t g = 0; same && g < actors.groups(); ++g) same = actors.net(g).spec == state_.actors.net(g).spec;
    if (!same) throw std::invalid_argument("PPO::set_actors: the actors differ in spaces, sharing or network shape");
    state_.actors = actors;
    for (auto& adam : state_.actor_adam) adam = nn::AdamState<float>(adam.first_moment.size());
  }
  /// @brief One critic network.
  /// @param group Its index.
  /// @return A const reference.
  [[nodiscard]] const nn::Mlp<float>& critic(std::size_t group) const { return state_.critics.at(group); }
  /// @brief One group's value normaliser.
  /// @param group Its index.
  /// @return A const reference.
  [[nodiscard]] const ValueNormalizer& value_normalizer(std::size_t group) const { return state_.value_norm.at(group); }
  /// @brief Iterations completed.
  /// @return The count.
  [[nodiscard]] std::uint64_t iterations() const noexcept { return state_.iteration; }
  /// @brief Joint environment steps collected.
  /// @return The count.
  [[nodiscard]] std::uint64_t timesteps() const noexcept { return state_.timesteps; }
  /// @brief Training episodes finished.
  /// @return The count.
  [[nodiscard]] std::uint64_t episodes() const noexcept { return state_.episodes; }
  /// @brief Forgets the recurrent networks' training states: every training environment's
  /// next step starts an episode. Call it after resetting the environments that iterate()
  /// steps (train() does); no-op for feed-forward networks.
  void reset_memory() {
    state_.memory = fresh_memory(spaces_.agents);
    for (Team& t : teams_) t.memory = fresh_memory(t.spaces.agents);
  }

  /// @brief Adds a team that iterate() may train on besides the learner's own, so that one
  /// learner trains teams of several sizes (train::Trainer::rotate_over()). The networks,
  /// optimisers, value normalisers, generators and counters are the learner's; the team
  /// keeps its own buffers and the recurrent training states of its columns (checkpointed).
  /// @param team The team's spaces: its agent count and global state may differ from the
  /// learner's, its observations and actions may not.
  /// @return The team's index for iterate() (1, 2, ...; 0 is the learner's own team).
  /// @throws std::invalid_argument unless the actors serve any team (Actors::serves_any_team())
  /// and the team's observations, actions and critic inputs have the learner's sizes.
  std::size_t add_team(Spaces team) {
    team.validate();
    const auto refuse = [](const std::string& why) { throw std::invalid_argument("PPO::add_team: " + why); };
    if (!state_.actors.serves_any_team()) {
      refuse(
          "only actors that share one network without agent ids, with the same actions for every agent, train "
          "teams of several sizes");
    }
    const bool same_actions = std::all_of(team.action_counts.begin(), team.action_counts.end(),
                                          [&](std::size_t c) { return c == spaces_.action_counts.front(); });
    if (team.observation_size != spaces_.observation_size || team.action_width != spaces_.action_width ||
        !same_actions) {
      refuse("the team's observations or actions differ from the learner's (team " + to_json(team).dump() +
             ", learner " + to_json(spaces_).dump() + ")");
    }
    const std::size_t inputs = Critic::input_size(team, config_), own = Critic::input_size(spaces_, config_);
    if (inputs != own) {
      refuse(std::string(name()) + "'s critic input has " + std::to_string(inputs) + " values for a team of " +
             std::to_string(team.agents) + " and " + std::to_string(own) + " for the learner's team of " +
             std::to_string(spaces_.agents) + ": this critic cannot take teams of several sizes (ippo's can)");
    }
    Team& t = teams_.emplace_back();
    t.memory = fresh_memory(team.agents);
    t.spaces = std::move(team);
    return teams_.size();
  }
  /// @brief The teams added by add_team().
  /// @return Their count (team indices run from 1 to it).
  [[nodiscard]] std::size_t added_teams() const noexcept { return teams_.size(); }

  /// @brief The options a VectorEnv for this learner needs (global states only for a
  /// critic that reads them).
  /// @param record_actions Keep action histories (for snapshots and checkpoints).
  /// @return The options.
  [[nodiscard]] static VectorEnvOptions vector_env_options(bool record_actions) {
    return VectorEnvOptions{.write_states = Critic::uses_state, .record_actions = record_actions};
  }

  /// @brief Spreads the work of every iteration over processes (see the file's notes): each
  /// process runs this learner with the same seed and config, on a VectorEnv spread over
  /// the same group (train() does that itself). Every process must make the same calls.
  /// @param group The processes; must outlive this object.
  void spread_over(distributed::Group& group) { group_ = &group; }

  // ------------------------------------------------------------------ without a Trainer

  /// @brief Trains on `config().num_envs` copies of @p env until @p budget timesteps have
  /// been collected (counting earlier calls), finishing the iteration that crosses it.
  /// @tparam E A copyable Environment with this learner's spaces.
  /// @param env The environment to copy.
  /// @param budget Total joint environment steps.
  /// @param callbacks Called after every iteration; `should_stop` ends training early.
  template <Environment E>
    requires std::copy_constructible<E>
  void train(E& env, Budget budget, callbacks_type& callbacks) {
    ThreadPool pool{threads_};
    std::vector<E> copies(config_.num_envs, env);
    VectorEnv<E> envs(std::move(copies), SeedTree{seed_}.stream(Stream::environments).child(state_.iteration), pool,
                      vector_env_options(false));
    envs.spread_over(*group_);
    envs.reset();
    reset_memory();
    while (state_.timesteps < budget.timesteps) {
      if (callbacks.should_stop && callbacks.should_stop()) break;
      const std::optional<IterationReport> report = iterate(envs, pool, {});
      if (report && callbacks.on_iteration) callbacks.on_iteration(*report);
    }
  }

  /// @brief The joint action for joint observations, each agent on its own observation.
  /// Not safe to call from several threads at once on one object (it reuses a buffer).
  /// @param observations `rows * observation_size` values (rows a multiple of the agent count).
  /// @param actions Receives one action per row.
  /// @param rng The generator for sampling.
  /// @param greedy Take the most likely action.
  void act(std::span<const float> observations, std::span<int> actions, Rng& rng, bool greedy) const {
    state_.actors.act(observations, {}, actions, rng, greedy, act_workspace_);
  }

  /// @brief Starts an episode for act(): a recurrent policy forgets what it saw.
  void begin_episode() const { Actors::begin_episode(act_workspace_); }

  /// @brief As act() above, with action masks.
  /// @param observations `rows * observation_size` values.
  /// @param masks `rows * action_width` flags, or empty.
  /// @param actions Receives one action per row.
  /// @param rng The generator for sampling.
  /// @param greedy Take the most likely action.
  void act(std::span<const float> observations, std::span<const std::uint8_t> masks, std::span<int> actions, Rng& rng,
           bool greedy) const {
    state_.actors.act(observations, masks, actions, rng, greedy, act_workspace_);
  }

  /// @brief Saves the learner's full state (networks, optimiser moments, value
  /// normalisers, generators, counters) atomically.
  /// @param path The file.
  void save(const std::filesystem::path& path) const {
    nn::Archive archive(path.string());
    write_state(archive);
    archive.write(path);
  }

  /// @brief Loads a state saved by save() (or a training checkpoint).
  /// @param path The file.
  /// @throws std::runtime_error if the file is damaged or was written for other spaces,
  /// hyperparameters, seed or algorithm.
  void load(const std::filesystem::path& path) { read_state(nn::Archive::read(path)); }

  // ------------------------------------------------------------------ building blocks

  /// @brief One iteration: collects `rollout_length(config())` steps in every environment,
  /// then updates the networks.
  /// @tparam E The environment type.
  /// @param envs `config().num_envs` environments with this learner's spaces (global states
  /// written if the critic reads them); their current episodes continue.
  /// @param pool The threads (the same pool @p envs steps on).
  /// @param stop Polled between steps and minibatches; when it returns true the iteration
  /// is abandoned half-done and nothing is returned (restore a saved state to continue).
  /// @param team Which team @p envs are: 0 for the learner's own, else an index add_team()
  /// returned (the environments then have that team's spaces).
  /// @return The iteration's report, or nothing if stopped.
  /// @throws std::invalid_argument for a team that was not added.
  template <Environment E>
  std::optional<IterationReport> iterate(VectorEnv<E>& envs, ThreadPool& pool, const std::function<bool()>& stop,
                                         std::size_t team = 0) {
    if (team == 0) return iterate_on(setup(), work_, envs, pool, stop);
    if (team > teams_.size()) {
      throw std::invalid_argument("PPO::iterate: team " + std::to_string(team) + " was not added (" +
                                  std::to_string(teams_.size()) + " teams were)");
    }
    Team& t = teams_[team - 1];
    // The team's recurrent states and agent count stand in for the learner's own for the
    // iteration, and go back however it ends.
    std::swap(state_.memory, t.memory);
    state_.actors.set_team(t.spaces.agents);
    const TeamRestorer restorer{[&] {
      std::swap(state_.memory, t.memory);
      state_.actors.set_team(spaces_.agents);
    }};
    return iterate_on(Setup{t.spaces, config_, *group_}, t.work, envs, pool, stop);
  }

  /// @brief Writes the full learner state into an archive: "meta" (JSON), the actors
  /// ("policy/..."), critics, Adam states, value normalisers, generators and counters, and
  /// for each added team k its recurrent states ("team/k/memory/...").
  /// @param archive The archive.
  void write_state(nn::Archive& archive) const {
    nlohmann::json meta = {{"algorithm", std::string(name())},
                           {"library_version", std::string(version_string)},
                           {"config", reflect::to_json(config_)},
                           {"spaces", to_json(spaces_)},
                           {"seed", seed_}};
    if (!teams_.empty()) meta["teams"] = team_sizes();  // absent: one team, as before teams were added
    archive.put_text("meta", meta.dump());
    ppo::save(archive, state_);
    for (std::size_t k = 0; k < teams_.size() && state_.recurrent(); ++k) {
      save_memory(archive, "team/" + std::to_string(k + 1) + "/", teams_[k].memory);
    }
  }

  /// @brief Restores a state written by write_state().
  /// @param archive The archive.
  /// @throws std::runtime_error naming the archive if it is for another algorithm, spaces,
  /// hyperparameters (the differing fields are listed) or seed, or is incomplete.
  void read_state(const nn::Archive& archive) {
    nlohmann::json meta;
    try {
      meta = nlohmann::json::parse(archive.text("meta"));
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'meta' is not valid JSON: ") + e.what());
    }
    try {
      const std::string algorithm = meta.at("algorithm").get<std::string>();
      if (algorithm != name()) {
        archive.fail("was written by " + algorithm + ", not " + std::string(name()));
      }
      const Spaces stored_spaces = spaces_from_json(meta.at("spaces"));
      if (!(stored_spaces == spaces_)) {
        archive.fail("was written for spaces " + to_json(stored_spaces).dump() + ", these are " +
                     to_json(spaces_).dump());
      }
      Config stored = config_;
      reflect::from_json(meta.at("config"), stored, archive.source() + " config");
      const std::vector<std::string> diff = reflect::differences(stored, config_);
      if (!diff.empty()) {
        std::string list;
        for (const std::string& d : diff) list += (list.empty() ? "" : "; ") + d;
        archive.fail("was written with other hyperparameters (checkpoint vs now): " + list);
      }
      const auto stored_seed = meta.at("seed").get<std::uint64_t>();
      if (stored_seed != seed_) {
        archive.fail("was written by a run with seed " + std::to_string(stored_seed) + ", this run has seed " +
                     std::to_string(seed_));
      }
      const auto stored_teams = meta.value("teams", std::vector<std::size_t>{});
      if (stored_teams != team_sizes()) {
        archive.fail("was written by a learner of the teams " + nlohmann::json(stored_teams).dump() +
                     " besides its own, this one has " + nlohmann::json(team_sizes()).dump());
      }
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'meta': ") + e.what());
    } catch (const std::invalid_argument& e) {
      archive.fail(e.what());
    }
    std::vector<TrainingMemory> read;  // the teams' recurrent states, put in once everything is read
    for (std::size_t k = 0; k < teams_.size() && state_.recurrent(); ++k) {
      load_memory(archive, "team/" + std::to_string(k + 1) + "/", read.emplace_back(teams_[k].memory));
    }
    ppo::load_into(archive, state_);
    for (std::size_t k = 0; k < read.size(); ++k) teams_[k].memory = std::move(read[k]);
  }

 private:
  static nn::MlpSpec network_spec(const Config& c, std::size_t inputs, std::size_t outputs, double output_gain) {
    return nn::MlpSpec{.inputs = inputs,
                       .hidden = c.hidden_sizes,
                       .outputs = outputs,
                       .activation = c.activation,
                       .input_norm = c.input_norm,
                       .hidden_gain = 0.0,
                       .output_gain = output_gain};
  }
  static Actors make_actors(const Spaces& s, const Config& c, std::uint64_t seed) {
    Rng init = SeedTree{seed}.stream(Stream::initialisation).child("actor").rng();
    nn::MlpSpec spec = network_spec(c, 0, 0, c.policy_gain);
    spec.recurrent = c.recurrent;
    if (c.conv_filters > 0) {
      spec.conv = {.channels = c.conv_planes[0], .height = c.conv_planes[1], .width = c.conv_planes[2],
                   .filters = c.conv_filters, .kernel = c.conv_kernel};
    }
    return Actors(s, c.share_parameters, c.agent_id, spec, init);
  }

  [[nodiscard]] Setup setup() const noexcept { return Setup{spaces_, config_, *group_}; }

  // One iteration of one team (iterate()).
  template <Environment E>
  std::optional<IterationReport> iterate_on(const Setup& setup, Workspace& work, VectorEnv<E>& envs, ThreadPool& pool,
                                            const std::function<bool()>& stop) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    EpisodeAccumulator episodes;
    if (!collect<Critic>(setup, state_, work, envs, pool, episodes, stop)) return std::nullopt;
    const auto collected = clock::now();
    UpdateStats update_stats;
    if (!update(setup, state_, work, pool, update_stats, stop)) return std::nullopt;
    ++state_.iteration;
    state_.timesteps += work.rollout.steps * work.rollout.envs;
    const EpisodeStats training = episodes.stats();
    state_.episodes += training.episodes;
    IterationReport report;
    report.iteration = state_.iteration;
    report.timesteps = state_.timesteps;
    report.episodes = state_.episodes;
    report.training = training;
    report.update = update_stats;
    report.collect_seconds = std::chrono::duration<double>(collected - start).count();
    report.update_seconds = std::chrono::duration<double>(clock::now() - collected).count();
    return report;
  }

  // Zeroed recurrent states for every column of a team of @p agents, each starting an episode.
  [[nodiscard]] TrainingMemory fresh_memory(std::size_t agents) const {
    const auto columns = static_cast<Eigen::Index>(agents * config_.num_envs);
    const auto actor = static_cast<Eigen::Index>(config_.recurrent),
               critic = static_cast<Eigen::Index>(config_.critic_recurrent);
    TrainingMemory m;
    m.actor = nn::Matrix<float>::Zero(actor, actor > 0 ? columns : 0);
    m.critic = nn::Matrix<float>::Zero(critic, critic > 0 ? columns : 0);
    m.starting.assign(has_recurrence(config_) ? static_cast<std::size_t>(columns) : 0, 1);
    return m;
  }

  [[nodiscard]] std::vector<std::size_t> team_sizes() const {
    std::vector<std::size_t> sizes;
    for (const Team& t : teams_) sizes.push_back(t.spaces.agents);
    return sizes;
  }

  // A team besides the learner's own (add_team()): its spaces, its iteration buffers and the
  // recurrent states of its columns.
  struct Team {
    Spaces spaces;
    Workspace work;
    TrainingMemory memory;
  };
  // Runs its function when it goes out of scope.
  struct TeamRestorer {
    std::function<void()> run;
    ~TeamRestorer() { run(); }
  };

  Spaces spaces_;
  Config config_;
  std::uint64_t seed_ = 0;
  std::size_t threads_ = 1;
  distributed::Group* group_ = &distributed::solo();
  LearnerState state_;  // what it learns and carries between iterations (and checkpoints)
  Workspace work_;      // the buffers of an iteration: sized on the first one, reused, never checkpointed
  mutable ActWorkspace act_workspace_;
  std::vector<Team> teams_;  // add_team(): team k is teams_[k - 1]
};

}  // namespace decpomdp::ppo
