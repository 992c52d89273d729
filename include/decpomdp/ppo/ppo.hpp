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
#include <array>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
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
#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/actors.hpp"
#include "decpomdp/ppo/batches.hpp"
#include "decpomdp/ppo/config.hpp"
#include "decpomdp/ppo/critic.hpp"
#include "decpomdp/ppo/gae.hpp"
#include "decpomdp/ppo/learner_state.hpp"
#include "decpomdp/ppo/loss.hpp"
#include "decpomdp/ppo/rollout.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/ppo/stats.hpp"
#include "decpomdp/ppo/value_norm.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/reflect.hpp"
#include "decpomdp/thread_pool.hpp"
#include "decpomdp/vector_env.hpp"
#include "decpomdp/version.hpp"

namespace decpomdp::ppo {

/// @brief Proximal policy optimisation for cooperative Dec-POMDPs, with a decentralised
/// (parameter-shared or per-agent) actor and a critic whose input is @p Critic.
///
/// `PPO<CentralisedCritic>` is MAPPO and `PPO<LocalCritic>` is IPPO (see mappo.hpp and
/// ippo.hpp). It models decpomdp::Algorithm (algorithm.hpp), which is what train::Trainer
/// uses for rollouts, logging, checkpoints and deployment; train() and act() run it
/// without a Trainer. Its data are the spaces, the config, the seed, the LearnerState
/// (learner_state.hpp: networks, optimiser moments, generators, counters; what checkpoints
/// hold) and the buffers an iteration reuses; its operations collect(), update() and the
/// small steps they are made of.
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
  static constexpr std::size_t chunk = 64;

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
    const auto columns = static_cast<Eigen::Index>(spaces_.agents * config_.num_envs);
    const auto actor = static_cast<Eigen::Index>(config_.recurrent), critic = static_cast<Eigen::Index>(config_.critic_recurrent);
    state_.memory = nn::Matrix<float>::Zero(actor, actor > 0 ? columns : 0);
    state_.critic_memory = nn::Matrix<float>::Zero(critic, critic > 0 ? columns : 0);
    state_.starting.assign(recurrent() ? static_cast<std::size_t>(columns) : 0, 1);
  }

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
  /// @return The iteration's report, or nothing if stopped.
  template <Environment E>
  std::optional<IterationReport> iterate(VectorEnv<E>& envs, ThreadPool& pool, const std::function<bool()>& stop) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    EpisodeAccumulator episodes;
    if (!collect(envs, pool, episodes, stop)) return std::nullopt;
    const auto collected = clock::now();
    UpdateStats update_stats;
    if (!update(pool, update_stats, stop)) return std::nullopt;
    ++state_.iteration;
    state_.timesteps += rollout_.steps * rollout_.envs;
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

  /// @brief Writes the full learner state into an archive: "meta" (JSON), the actors
  /// ("policy/..."), critics, Adam states, value normalisers, generators and counters.
  /// @param archive The archive.
  void write_state(nn::Archive& archive) const {
    const nlohmann::json meta = {{"algorithm", std::string(name())},
                                 {"library_version", std::string(version_string)},
                                 {"config", reflect::to_json(config_)},
                                 {"spaces", to_json(spaces_)},
                                 {"seed", seed_}};
    archive.put_text("meta", meta.dump());
    ppo::save(archive, state_);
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
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'meta': ") + e.what());
    } catch (const std::invalid_argument& e) {
      archive.fail(e.what());
    }
    ppo::load_into(archive, state_);
  }

 private:
  // Per-slot buffers: one forward/backward of a chunk, and its gradient and statistics.
  struct Scratch {
    nn::MlpWorkspace<float> actor;
    nn::MlpWorkspace<float> critic;
    nn::Vector<float> actor_grad;
    nn::Vector<float> critic_grad;
    std::vector<float> log_probs;
    double policy_loss = 0.0, value_loss = 0.0, entropy = 0.0, kl = 0.0, clipped = 0.0;
  };
  // A contiguous run of columns within one step that one network evaluates.
  struct Task {
    std::size_t group = 0;
    std::size_t begin = 0;
    std::size_t count = 0;
  };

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
    return Actors(s, c.share_parameters, c.agent_id, spec, init);
  }

  // Buffers are sized on the first iteration (the thread count is known then) and reused.
  void ensure_buffers(std::size_t threads) {
    const std::size_t steps = rollout_length(config_);
    const std::size_t envs = config_.num_envs;
    const std::size_t agents = spaces_.agents;
    const std::size_t width = spaces_.action_width;
    const std::size_t critic_in = Critic::input_size(spaces_, config_);
    if (rollout_.size() == 0) {
      rollout_.allocate(steps, envs, agents, width, state_.actors.input_size(), critic_in, config_.recurrent,
                        config_.critic_recurrent);
      step_logits_.resize(static_cast<Eigen::Index>(width), static_cast<Eigen::Index>(rollout_.per_step()));
      staging_.resize(static_cast<Eigen::Index>(critic_in), static_cast<Eigen::Index>(rollout_.per_step()));
      staging_values_.assign(rollout_.per_step(), 0.0f);
      staging_columns_.reserve(rollout_.per_step());
      joint_actions_.assign(rollout_.per_step(), 0);
      indices_.reserve(rollout_.size());
      sequences_.reserve(rollout_.size());
      minibatch_.allocate(std::min(config_.minibatch_size, rollout_.size()), width, state_.actors.input_size(),
                          critic_in, config_.recurrent, config_.critic_recurrent);
      staging_memory_.resize(static_cast<Eigen::Index>(config_.critic_recurrent), static_cast<Eigen::Index>(chunk));
      staging_starts_.assign(chunk, 0);
      actor_total_ = nn::Vector<float>::Zero(state_.actors.net(0).parameters.size());
      critic_total_ = nn::Vector<float>::Zero(state_.critics[0].parameters.size());
      log_probs_.assign(width, 0.0f);
      group_values_.reserve(rollout_.size());
      // The inference tasks of one step: each network's columns in chunks.
      for (std::size_t g = 0; g < groups(); ++g) {
        const std::size_t first = config_.share_parameters ? 0 : g * envs;
        const std::size_t count = config_.share_parameters ? rollout_.per_step() : envs;
        for (std::size_t b = 0; b < count; b += chunk) tasks_.push_back({g, first + b, std::min(chunk, count - b)});
      }
    }
    if (scratch_.size() < threads) {
      scratch_.resize(threads);
      for (Scratch& s : scratch_) {
        if (s.actor.capacity != 0) continue;
        s.actor.resize(state_.actors.net(0).spec, chunk);
        s.critic.resize(state_.critics[0].spec, chunk);
        s.actor_grad = nn::Vector<float>::Zero(actor_total_.size());
        s.critic_grad = nn::Vector<float>::Zero(critic_total_.size());
        s.log_probs.assign(width, 0.0f);
      }
    }
  }

  template <Environment E>
  void check_envs(const VectorEnv<E>& envs) const {
    if (envs.num_envs() != config_.num_envs || envs.num_agents() != spaces_.agents ||
        envs.observation_size() != spaces_.observation_size || envs.state_size() != spaces_.state_size ||
        envs.max_action_count() != spaces_.action_width) {
      throw std::invalid_argument("PPO: the VectorEnv has " + std::to_string(envs.num_envs()) + " environments of " +
                                  std::to_string(envs.num_agents()) + " agents; the learner expects config.num_envs = " +
                                  std::to_string(config_.num_envs) + " environments with spaces " +
                                  to_json(spaces_).dump());
    }
    if (Critic::uses_state && spaces_.state_size > 0 && envs.states().empty()) {
      throw std::invalid_argument("PPO: the critic reads global states; build the VectorEnv with write_states");
    }
  }

  // Writes a chunk of one step's columns into the rollout: the networks' inputs, the masks,
  // and for recurrent networks the states entering the step and the episode starts (spread,
  // every process writes every chunk from the shared observations).
  void write_task_inputs(const Task& task, std::size_t base, std::span<const float> obs, std::span<const float> states,
                         std::span<const std::uint8_t> env_masks) {
    const std::size_t E = rollout_.envs, A = rollout_.agents, O = spaces_.observation_size,
                      S = spaces_.state_size, K = rollout_.width;
    for (std::size_t c = task.begin; c < task.begin + task.count; ++c) {
      const std::size_t a = c / E, e = c % E, row = e * A + a, col = base + c;
      const auto observation = obs.subspan(row * O, O);
      const auto state = Critic::uses_state ? states.subspan(e * S, S) : std::span<const float>{};
      state_.actors.write_input(observation, a, rollout_.actor_inputs.col(static_cast<Eigen::Index>(col)).data());
      Critic::write(observation, state, a, spaces_, config_,
                    rollout_.critic_inputs.col(static_cast<Eigen::Index>(col)).data());
      state_.actors.effective_mask(a, env_masks.subspan(row * K, K),
                                   std::span<std::uint8_t>(rollout_.masks).subspan(col * K, K));
    }
    if (!recurrent()) return;
    const auto first = static_cast<Eigen::Index>(base + task.begin), from = static_cast<Eigen::Index>(task.begin);
    const auto n = static_cast<Eigen::Index>(task.count);
    std::copy_n(state_.starting.begin() + from, n, rollout_.starts.begin() + first);
    if (config_.recurrent > 0) rollout_.memory.middleCols(first, n) = state_.memory.middleCols(from, n);
    if (config_.critic_recurrent > 0)
      rollout_.critic_memory.middleCols(first, n) = state_.critic_memory.middleCols(from, n);
  }

  // A chunk's episode starts are used: its next step continues the episodes.
  void clear_starts(const Task& task) {
    if (recurrent())
      std::fill_n(state_.starting.begin() + static_cast<std::ptrdiff_t>(task.begin), task.count, std::uint8_t{0});
  }

  // Writes a chunk of one step's columns (write_task_inputs()) and evaluates actor and critic.
  void infer_task(const Task& task, std::size_t base, std::span<const float> obs, std::span<const float> states,
                  std::span<const std::uint8_t> env_masks, Scratch& s) {
    write_task_inputs(task, base, obs, states, env_masks);
    const auto first = static_cast<Eigen::Index>(base + task.begin);
    const auto n = static_cast<Eigen::Index>(task.count);
    const auto columns = [&](nn::Matrix<float>& m) { return m.middleCols(static_cast<Eigen::Index>(task.begin), n); };
    const auto starting = recurrent() ? std::span<std::uint8_t>(state_.starting).subspan(task.begin, task.count)
                                      : std::span<std::uint8_t>{};
    // A recurrent network reads its state of each column (recorded by write_task_inputs())
    // and its new state replaces it.
    const auto run = [&](const nn::Mlp<float>& net, nn::MlpWorkspace<float>& ws, const auto& inputs,
                         nn::Matrix<float>& memory) {
      if (net.spec.recurrent == 0) return nn::forward(net, inputs, ws);
      const auto out = nn::forward(net, inputs, ws, columns(memory), starting);
      columns(memory) = ws.gru.outputs.leftCols(n);
      return out;
    };
    step_logits_.middleCols(static_cast<Eigen::Index>(task.begin), n) =
        run(state_.actors.net(task.group), s.actor, rollout_.actor_inputs.middleCols(first, n), state_.memory);
    const auto v =
        run(state_.critics[task.group], s.critic, rollout_.critic_inputs.middleCols(first, n), state_.critic_memory);
    clear_starts(task);
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto col = static_cast<std::size_t>(first + j);
      rollout_.values[col] = v(0, j);
      rollout_.estimates[col] = static_cast<float>(state_.value_norm[task.group].denormalize(v(0, j)));
    }
  }

  // Values (return scale) of the given columns of one step, with critic inputs written
  // from @p obs / @p states rows; used for truncation bootstraps (@p continuing: the final
  // observation continues its episode) and the last values. A recurrent critic runs one step
  // from its current state and keeps it.
  void stage_values(std::span<const std::size_t> columns, std::span<const float> obs, std::span<const float> states,
                    bool continuing, Scratch& s) {
    const std::size_t E = rollout_.envs, A = rollout_.agents, O = spaces_.observation_size, S = spaces_.state_size;
    for (std::size_t p = 0; p < columns.size(); ++p) {
      const std::size_t a = columns[p] / E, e = columns[p] % E, row = e * A + a;
      const auto state = Critic::uses_state ? states.subspan(e * S, S) : std::span<const float>{};
      Critic::write(obs.subspan(row * O, O), state, a, spaces_, config_, staging_.col(static_cast<Eigen::Index>(p)).data());
    }
    // Runs of one group, in chunks (the columns are in step order, so a group's are contiguous).
    for (std::size_t p = 0; p < columns.size();) {
      const std::size_t g = state_.actors.group_of(columns[p] / E);
      std::size_t q = p;
      while (q < columns.size() && q - p < chunk && state_.actors.group_of(columns[q] / E) == g) ++q;
      const auto inputs = staging_.middleCols(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(q - p));
      const auto v = [&] {
        if (config_.critic_recurrent == 0) return nn::forward(state_.critics[g], inputs, s.critic);
        for (std::size_t i = p; i < q; ++i) {
          staging_memory_.col(static_cast<Eigen::Index>(i - p)) =
              state_.critic_memory.col(static_cast<Eigen::Index>(columns[i]));
          staging_starts_[i - p] = continuing ? 0 : state_.starting[columns[i]];
        }
        return nn::forward(state_.critics[g], inputs, s.critic,
                           staging_memory_.leftCols(static_cast<Eigen::Index>(q - p)),
                           std::span<const std::uint8_t>(staging_starts_).first(q - p));
      }();
      for (std::size_t i = p; i < q; ++i) {
        staging_values_[i] =
            static_cast<float>(state_.value_norm[g].denormalize(v(0, static_cast<Eigen::Index>(i - p))));
      }
      p = q;
    }
  }

  template <Environment E>
  bool collect(VectorEnv<E>& envs, ThreadPool& pool, EpisodeAccumulator& episodes, const std::function<bool()>& stop) {
    check_envs(envs);
    ensure_buffers(pool.size());
    const std::size_t T = rollout_.steps, En = rollout_.envs, A = rollout_.agents, K = rollout_.width;
    const std::size_t R = rollout_.per_step();
    for (std::size_t t = 0; t < T; ++t) {
      if (stop && stop()) return false;
      const std::size_t base = t * R;
      const auto obs = envs.observations();
      const auto states = envs.states();
      const auto env_masks = envs.action_masks();
      const distributed::Block mine = group_->block(tasks_.size());
      pool.for_each_chunk(tasks_.size(), [&](std::size_t b, std::size_t e, std::size_t thread) {
        for (std::size_t i = b; i < e; ++i) {
          if (mine.contains(i)) {
            infer_task(tasks_[i], base, obs, states, env_masks, scratch_[thread]);
          } else {  // another process evaluates it
            write_task_inputs(tasks_[i], base, obs, states, env_masks);
            clear_starts(tasks_[i]);
          }
        }
      });
      share_inference(base);
      for (std::size_t c = 0; c < R; ++c) {
        const std::size_t col = base + c;
        const std::span<const std::uint8_t> mask(rollout_.masks.data() + col * K, K);
        nn::masked_log_softmax<float>(std::span<const float>(step_logits_.col(static_cast<Eigen::Index>(c)).data(), K),
                                      mask, log_probs_);
        const int action = nn::sample<float>(log_probs_, mask, state_.sampling);
        rollout_.actions[col] = action;
        rollout_.log_probs[col] = log_probs_[static_cast<std::size_t>(action)];
        joint_actions_[(c % En) * A + c / En] = action;
      }
      envs.step(joint_actions_);
      const auto rewards = envs.rewards();
      const auto outcomes = envs.outcomes();
      staging_columns_.clear();
      for (std::size_t c = 0; c < R; ++c) {
        const std::size_t a = c / En, e = c % En, col = base + c;
        rollout_.rewards[col] = rewards[e * A + a];
        rollout_.terminated[col] = outcomes[e].terminated ? 1 : 0;
        rollout_.truncated[col] = outcomes[e].truncated && !outcomes[e].terminated ? 1 : 0;
        rollout_.bootstrap[col] = 0.0f;
        if (rollout_.truncated[col] != 0) staging_columns_.push_back(c);
        if (!state_.starting.empty() && outcomes[e].done()) state_.starting[c] = 1;
      }
      if (!staging_columns_.empty()) {
        stage_values(staging_columns_, envs.final_observations(), envs.final_states(), /*continuing=*/true, scratch_[0]);
        for (std::size_t p = 0; p < staging_columns_.size(); ++p) rollout_.bootstrap[base + staging_columns_[p]] = staging_values_[p];
      }
      for (std::size_t e = 0; e < En; ++e) {
        if (outcomes[e].done()) episodes.add(envs.episode(e));
      }
    }
    staging_columns_.clear();
    for (std::size_t c = 0; c < R; ++c) staging_columns_.push_back(c);
    stage_values(staging_columns_, envs.observations(), envs.states(), /*continuing=*/false, scratch_[0]);
    std::copy(staging_values_.begin(), staging_values_.begin() + static_cast<std::ptrdiff_t>(R), rollout_.last_values.begin());
    return true;
  }

  // One shard of a minibatch: forward, per-sample loss gradients, backward, for both networks.
  void shard_gradients(std::size_t g, std::size_t begin, std::size_t count, double inv_m, Scratch& s) {
    s.actor_grad.setZero();
    s.critic_grad.setZero();
    s.policy_loss = s.value_loss = s.entropy = s.kl = s.clipped = 0.0;
    const std::size_t K = rollout_.width;
    const auto first = static_cast<Eigen::Index>(begin);
    const auto n = static_cast<Eigen::Index>(count);
    const auto actor_in = minibatch_.actor_inputs.middleCols(first, n);
    const auto logits = [&] {
      if (state_.actors.recurrent() == 0) return nn::forward(state_.actors.net(g), actor_in, s.actor);
      // The shard holds whole sequences, time-major, each from its recorded entering state.
      const std::size_t L = sequence_length();
      return nn::forward(
          state_.actors.net(g), actor_in, s.actor,
          minibatch_.memory.middleCols(static_cast<Eigen::Index>(begin / L), static_cast<Eigen::Index>(count / L)),
          std::span<const std::uint8_t>(minibatch_.starts).subspan(begin, count));
    }();
    auto dlogits = nn::output_gradient(s.actor);
    const auto entropy_weight = static_cast<float>(-config_.entropy_coef * inv_m);
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto i = static_cast<std::size_t>(first + j);
      const std::span<const std::uint8_t> mask(minibatch_.masks.data() + i * K, K);
      nn::masked_log_softmax<float>(std::span<const float>(logits.col(j).data(), K), mask, s.log_probs);
      const int action = minibatch_.actions[i];
      const PolicyTerms p = clipped_surrogate(s.log_probs[static_cast<std::size_t>(action)], minibatch_.old_log_probs[i],
                                              minibatch_.advantages[i], config_.clip);
      const float h = nn::entropy<float>(s.log_probs, mask);
      nn::log_prob_entropy_gradient<float>(s.log_probs, mask, action, static_cast<float>(p.d_log_prob * inv_m),
                                           entropy_weight, std::span<float>(dlogits.col(j).data(), K));
      s.policy_loss += p.loss;
      s.entropy += h;
      s.kl += p.approx_kl;
      s.clipped += p.clipped ? 1.0 : 0.0;
    }
    nn::backward(state_.actors.net(g), actor_in, s.actor, s.actor_grad);
    const auto critic_in = minibatch_.critic_inputs.middleCols(first, n);
    const auto v = [&] {
      if (config_.critic_recurrent == 0) return nn::forward(state_.critics[g], critic_in, s.critic);
      const std::size_t L = sequence_length();
      return nn::forward(state_.critics[g], critic_in, s.critic,
                         minibatch_.critic_memory.middleCols(static_cast<Eigen::Index>(begin / L),
                                                             static_cast<Eigen::Index>(count / L)),
                         std::span<const std::uint8_t>(minibatch_.starts).subspan(begin, count));
    }();
    auto dv = nn::output_gradient(s.critic);
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto i = static_cast<std::size_t>(first + j);
      const ValueTerms vt =
          value_loss(v(0, j), minibatch_.old_values[i], minibatch_.targets[i], config_.value_clip, config_.huber_delta);
      dv(0, j) = static_cast<float>(config_.value_coef * vt.d_value * inv_m);
      s.value_loss += vt.loss;
    }
    nn::backward(state_.critics[g], critic_in, s.critic, s.critic_grad);
  }

  // A shard's statistics: policy loss, value loss, entropy, KL, clipped samples.
  using ShardLosses = std::array<double, 5>;
  static ShardLosses shard_losses(const Scratch& s) { return {s.policy_loss, s.value_loss, s.entropy, s.kl, s.clipped}; }

  // Sums over an update's gradient steps, for its UpdateStats.
  struct UpdateSums {
    ShardLosses losses{};
    double samples = 0, actor_norm = 0, critic_norm = 0;
    std::uint64_t steps = 0;
  };

  // The update: advantages by GAE, then per network `epochs` passes over its samples in
  // shuffled minibatches, one Adam step each (an epoch whose minibatch passes the KL limit
  // ends the network's update).
  bool update(ThreadPool& pool, UpdateStats& out, const std::function<bool()>& stop) {
    const Rollout& r = rollout_;
    compute_gae(GaeInput{r.steps, r.per_step(), r.rewards, r.estimates, r.terminated, r.truncated, r.bootstrap,
                         r.last_values},
                config_.gamma, config_.gae_lambda, rollout_.advantages, rollout_.returns);
    UpdateSums sums;
    std::uint64_t epochs_done = 0;
    for (std::size_t g = 0; g < groups(); ++g) {
      prepare_group(g);
      const std::size_t M = std::min(config_.minibatch_size, indices_.size()) / sequence_length();
      bool kl_stop = false;
      std::uint64_t group_epochs = 0;
      for (std::size_t epoch = 0; epoch < config_.epochs && !kl_stop; ++epoch) {
        state_.shuffling.shuffle(std::span<std::size_t>(sequences_));
        for (std::size_t start = 0; start < sequences_.size() && !kl_stop; start += M) {
          if (stop && stop()) return false;
          const std::size_t picked = std::min(M, sequences_.size() - start);
          kl_stop = !minibatch_step(g, std::span<const std::size_t>(sequences_).subspan(start, picked), pool, sums);
        }
        if (!kl_stop) ++group_epochs;
      }
      epochs_done = g == 0 ? group_epochs : std::min(epochs_done, group_epochs);
    }
    out = update_stats(sums, epochs_done);
    return true;
  }

  // One gradient step of network group g on the picked sequences; false (and no step)
  // when the minibatch's approximate KL passes 1.5 x target_kl.
  bool minibatch_step(std::size_t g, std::span<const std::size_t> picked, ThreadPool& pool, UpdateSums& sums) {
    const std::size_t m = picked.size() * sequence_length();
    gather_sequences(rollout_, picked, sequence_length(), chunk, minibatch_);
    const double inv_m = 1.0 / static_cast<double>(m);
    const ShardLosses losses = minibatch_gradient(g, m, inv_m, pool);
    if (config_.target_kl > 0 && losses[3] * inv_m > 1.5 * config_.target_kl) return false;
    sums.actor_norm += nn::clip_by_global_norm(actor_total_, config_.max_grad_norm);
    sums.critic_norm += nn::clip_by_global_norm(critic_total_, config_.max_grad_norm);
    // During the warm-up the critic learns the values of the initial policy first.
    if (state_.iteration >= config_.actor_warmup) {
      const nn::AdamConfig actor_opt{config_.actor_learning_rate, 0.9, 0.999, config_.adam_epsilon};
      nn::adam_step(actor_opt, state_.actor_adam[g], state_.actors.net(g).parameters, actor_total_);
    }
    const nn::AdamConfig critic_opt{config_.critic_learning_rate, 0.9, 0.999, config_.adam_epsilon};
    nn::adam_step(critic_opt, state_.critic_adam[g], state_.critics[g].parameters, critic_total_);
    for (std::size_t k = 0; k < losses.size(); ++k) sums.losses[k] += losses[k];
    sums.samples += static_cast<double>(m);
    ++sums.steps;
    return true;
  }

  // The gradient of the m gathered samples of group g into actor_total_ / critic_total_:
  // shards of `chunk` samples computed on the threads (and spread over the processes),
  // summed in shard order whoever computed them. Returns the summed losses.
  ShardLosses minibatch_gradient(std::size_t g, std::size_t m, double inv_m, ThreadPool& pool) {
    const std::size_t shards = (m + chunk - 1) / chunk;
    const std::size_t slots = std::min(pool.size(), scratch_.size());
    actor_total_.setZero();
    critic_total_.setZero();
    ShardLosses sums{};
    const distributed::Block mine = group_->block(shards);
    for (std::size_t wave = mine.begin; wave < mine.end; wave += slots) {
      const std::size_t n = std::min(slots, mine.end - wave);
      pool.parallel_for(n, [&](std::size_t j) {
        const std::size_t begin = (wave + j) * chunk;
        shard_gradients(g, begin, std::min(chunk, m - begin), inv_m, scratch_[j]);
      });
      for (std::size_t j = 0; j < n; ++j) {  // fixed order: shard by shard
        if (group_->spread()) {
          pack_shard(scratch_[j], wave + j - mine.begin);
        } else {
          add_shard(scratch_[j].actor_grad, scratch_[j].critic_grad, shard_losses(scratch_[j]), sums);
        }
      }
    }
    if (group_->spread()) chain_shards(shards, mine, sums);
    return sums;
  }

  // The means an update reports.
  [[nodiscard]] UpdateStats update_stats(const UpdateSums& sums, std::uint64_t epochs) const {
    UpdateStats out;
    out.explained_variance = ppo::explained_variance(rollout_);
    out.gradient_steps = sums.steps;
    if (sums.samples > 0) {
      const auto [policy, value, entropy, kl, clipped] = sums.losses;
      out.policy_loss = policy / sums.samples;
      out.value_loss = value / sums.samples;
      out.entropy = entropy / sums.samples;
      out.approx_kl = kl / sums.samples;
      out.clip_fraction = clipped / sums.samples;
      out.actor_grad_norm = sums.actor_norm / static_cast<double>(sums.steps);
      out.critic_grad_norm = sums.critic_norm / static_cast<double>(sums.steps);
    }
    out.epochs = epochs;
    return out;
  }

  // Adds one shard to the minibatch's sums (the gradients to actor_total_ and critic_total_).
  template <class ActorGrad, class CriticGrad>
  void add_shard(const ActorGrad& actor, const CriticGrad& critic, const ShardLosses& losses, ShardLosses& sums) {
    actor_total_ += actor;
    critic_total_ += critic;
    for (std::size_t k = 0; k < losses.size(); ++k) sums[k] += losses[k];
  }

  // Spread: a shard's gradients and statistics as one record of record_size() floats (the
  // statistics' bytes after the gradients); shard_records_ keeps this process's shards.
  [[nodiscard]] std::size_t record_size() const noexcept {
    return static_cast<std::size_t>(actor_total_.size() + critic_total_.size()) + 2 * 5;
  }
  static void write_record(const nn::Vector<float>& actor, const nn::Vector<float>& critic, const ShardLosses& losses,
                           float* out) {
    std::copy_n(actor.data(), actor.size(), out);
    std::copy_n(critic.data(), critic.size(), out + actor.size());
    std::memcpy(out + actor.size() + critic.size(), losses.data(), sizeof(losses));
  }
  void pack_shard(const Scratch& s, std::size_t slot) {
    const std::size_t stride = record_size();
    if (shard_records_.size() < (slot + 1) * stride) shard_records_.resize((slot + 1) * stride);
    write_record(s.actor_grad, s.critic_grad, shard_losses(s), shard_records_.data() + slot * stride);
  }
  // Spread: the sum of a minibatch's shards in shard order, passed along the processes that
  // hold shards: each receives the sum of the shards before its block from the previous
  // one, adds its own (packed, slot k = its k-th) and passes the sum on; the last one's sum
  // goes to all. The additions are one process's, in its order; a process receives two
  // gradients' worth.
  void chain_shards(std::size_t shards, distributed::Block mine, ShardLosses& sums) {
    const std::size_t stride = record_size(), rank = group_->rank(), ranks = group_->size();
    const auto holds = [&](std::size_t r) { return distributed::block_of(shards, r, ranks).size() > 0; };
    std::size_t last = ranks - 1;
    while (!holds(last)) --last;
    const auto P = actor_total_.size(), Q = critic_total_.size();
    partial_.resize(stride);
    const auto read_partial = [&] {
      actor_total_ = Eigen::Map<const nn::Vector<float>>(partial_.data(), P);
      critic_total_ = Eigen::Map<const nn::Vector<float>>(partial_.data() + P, Q);
      std::memcpy(sums.data(), partial_.data() + P + Q, sizeof(sums));
    };
    if (mine.size() > 0) {
      std::size_t previous = rank;
      while (previous > 0 && !holds(previous - 1)) --previous;
      if (previous > 0) {
        group_->receive_bytes(std::as_writable_bytes(std::span<float>(partial_)), previous - 1);
        read_partial();
      }
    }
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const float* record = shard_records_.data() + k * stride;
      ShardLosses losses{};
      std::memcpy(losses.data(), record + P + Q, sizeof(losses));
      add_shard(Eigen::Map<const nn::Vector<float>>(record, P), Eigen::Map<const nn::Vector<float>>(record + P, Q),
                losses, sums);
    }
    write_record(actor_total_, critic_total_, sums, partial_.data());
    if (mine.size() > 0 && rank < last) {
      std::size_t next = rank + 1;
      while (!holds(next)) ++next;
      group_->send_bytes(std::as_bytes(std::span<const float>(partial_)), next);
    }
    group_->broadcast_bytes(std::as_writable_bytes(std::span<float>(partial_)), last);
    read_partial();
  }

  // Spread: every process receives the networks' outputs for every column of this step (the
  // chunks of each process's block of tasks_, contiguous in column order); the inputs each
  // process wrote itself.
  void share_inference(std::size_t base) {
    if (!group_->spread()) return;
    const std::size_t ranks = group_->size(), R = rollout_.per_step();
    column_bounds_.assign(ranks + 1, R);
    for (std::size_t r = 0; r < ranks; ++r) {
      const std::size_t t = distributed::block_of(tasks_.size(), r, ranks).begin;
      if (t < tasks_.size()) column_bounds_[r] = tasks_[t].begin;
    }
    const auto share_columns = [&](nn::Matrix<float>& m, std::size_t first) {
      if (m.size() == 0) return;
      const auto rows = static_cast<std::size_t>(m.rows());
      group_->gather_ranges(std::span<float>(m.data() + first * rows, R * rows), column_bounds_, rows);
    };
    share_columns(step_logits_, 0);
    share_columns(state_.memory, 0);
    share_columns(state_.critic_memory, 0);
    group_->gather_ranges(std::span<float>(rollout_.values).subspan(base), column_bounds_, 1);
    group_->gather_ranges(std::span<float>(rollout_.estimates).subspan(base), column_bounds_, 1);
  }

  // Network group g's samples and training sequences (indices_, sequences_); updates the
  // group's value normaliser with their returns, then writes their targets and advantages.
  void prepare_group(std::size_t g) {
    group_samples(rollout_, state_.actors, g, sequence_length(), indices_, sequences_);
    write_targets_and_advantages(rollout_, indices_, state_.value_norm[g], config_.value_normalization,
                                 config_.normalize_advantages, group_values_);
  }

  // Whether the actor or the critic is recurrent.
  [[nodiscard]] bool recurrent() const noexcept { return config_.recurrent > 0 || config_.critic_recurrent > 0; }
  // Steps per training sequence: 1 when both networks are feed-forward.
  [[nodiscard]] std::size_t sequence_length() const noexcept { return recurrent() ? config_.recurrent_chunk : 1; }

  Spaces spaces_;
  Config config_;
  std::uint64_t seed_ = 0;
  std::size_t threads_ = 1;
  distributed::Group* group_ = &distributed::solo();
  LearnerState state_;  // what it learns and carries between iterations (and checkpoints)

  // Buffers of an iteration: sized on the first one, reused, never checkpointed.

  Rollout rollout_;
  std::vector<Task> tasks_;
  std::vector<Scratch> scratch_;
  nn::Matrix<float> step_logits_;
  nn::Matrix<float> staging_;
  std::vector<float> staging_values_;
  std::vector<std::size_t> staging_columns_;
  std::vector<int> joint_actions_;
  std::vector<float> log_probs_;
  std::vector<std::size_t> indices_;
  std::vector<std::size_t> sequences_;
  nn::Matrix<float> staging_memory_;
  std::vector<std::uint8_t> staging_starts_;
  std::vector<float> group_values_;
  Minibatch minibatch_;
  nn::Vector<float> actor_total_;
  nn::Vector<float> critic_total_;
  std::vector<float> shard_records_;       // spread: this process's shards of a minibatch
  std::vector<float> partial_;             // spread: a sum of shards passed between processes
  std::vector<std::size_t> column_bounds_;  // spread: each process's first inference column
  mutable ActWorkspace act_workspace_;
};

}  // namespace decpomdp::ppo
