/// @file actors.hpp
/// @brief The decentralised policy: one actor network shared by all agents (or one per
/// agent), each agent acting on its own observation only.
///
/// An agent's input is its observation, followed by its one-hot identity when agents share
/// the network and `agent_id` is set. Its action mask is the environment's mask (if any)
/// with every action at or beyond the agent's own action count removed, so agents with
/// fewer actions than the policy's output width never choose a missing action.
///
/// Greedy-only actors (set_greedy_only(), value-based learners whose outputs are utilities,
/// not logits) take the highest allowed output even when asked to sample.
///
/// A recurrent actor (a network with a GRU) carries a state per row from one act() call to
/// the next inside its ActWorkspace: row r's state is what row r saw before. begin_episode()
/// marks every row as starting an episode (its state entering the next step is zero).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decpomdp/nn/categorical.hpp"
#include "decpomdp/nn/mlp.hpp"
#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/ppo/spaces.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::ppo {

/// @brief Buffers for Actors::act, grown on demand (so a loop that acts on batches of one
/// size allocates only on its first call), and a recurrent actor's state per row.
struct ActWorkspace {
  nn::Matrix<float> inputs;        ///< network inputs of one group, column per row
  nn::Matrix<float> logits;        ///< logits of every row, in row order
  nn::MlpWorkspace<float> network;  ///< the forward pass
  std::vector<float> log_probs;    ///< one distribution
  std::vector<std::uint8_t> mask;  ///< one row's effective mask
  std::vector<std::size_t> rows;   ///< rows of the group being evaluated
  nn::Matrix<float> memory;        ///< recurrent actors: the state after each row's last step
  std::vector<std::uint8_t> starting;  ///< recurrent actors: the row's next step starts an episode
  nn::Matrix<float> entering;      ///< the states entering one group's rows
  std::vector<std::uint8_t> starts;  ///< the start flags of one group's rows
};

/// @brief The actor networks and how agents map onto them.
class Actors {
 public:
  /// @brief Freshly initialised actors.
  /// @param spaces The environment's spaces.
  /// @param share_parameters One network for all agents (else one per agent).
  /// @param agent_id Shared networks also see a one-hot agent id.
  /// @param hidden The network's hidden layers, activation and LayerNorm (inputs and
  /// outputs are set here from the spaces).
  /// @param init The generator for the weights.
  Actors(Spaces spaces, bool share_parameters, bool agent_id, nn::MlpSpec hidden, Rng& init)
      : spaces_(std::move(spaces)), share_(share_parameters), agent_id_(agent_id && share_parameters) {
    spaces_.validate();
    hidden.inputs = input_size();
    hidden.outputs = spaces_.action_width;
    for (std::size_t g = 0; g < groups(); ++g) nets_.push_back(nn::make_mlp<float>(hidden, init));
  }

  /// @brief Actors from existing networks (as loaded from a file).
  /// @param spaces The environment's spaces.
  /// @param share_parameters One network for all agents.
  /// @param agent_id Shared networks see a one-hot agent id.
  /// @param nets One network, or one per agent.
  /// @throws std::invalid_argument if the networks do not fit the spaces.
  Actors(Spaces spaces, bool share_parameters, bool agent_id, std::vector<nn::Mlp<float>> nets)
      : spaces_(std::move(spaces)), share_(share_parameters), agent_id_(agent_id && share_parameters),
        nets_(std::move(nets)) {
    spaces_.validate();
    if (nets_.size() != groups()) {
      throw std::invalid_argument("Actors: expected " + std::to_string(groups()) + " networks, got " +
                                  std::to_string(nets_.size()));
    }
    for (const auto& net : nets_) {
      if (net.spec.inputs != input_size() || net.spec.outputs != spaces_.action_width) {
        throw std::invalid_argument("Actors: a network maps " + std::to_string(net.spec.inputs) + " inputs to " +
                                    std::to_string(net.spec.outputs) + " actions; the spaces need " +
                                    std::to_string(input_size()) + " to " + std::to_string(spaces_.action_width));
      }
    }
  }

  /// @brief The spaces the actors act in.
  /// @return The spaces.
  [[nodiscard]] const Spaces& spaces() const noexcept { return spaces_; }
  /// @brief Whether all agents share one network.
  /// @return true if shared.
  [[nodiscard]] bool share_parameters() const noexcept { return share_; }
  /// @brief Whether the input includes a one-hot agent id.
  /// @return true if it does.
  [[nodiscard]] bool agent_id() const noexcept { return agent_id_; }
  /// @brief Number of networks.
  /// @return 1 if shared, else the agent count.
  [[nodiscard]] std::size_t groups() const noexcept { return share_ ? 1 : spaces_.agents; }
  /// @brief The network an agent uses.
  /// @param agent The agent.
  /// @return Its group index.
  [[nodiscard]] std::size_t group_of(std::size_t agent) const noexcept { return share_ ? 0 : agent; }
  /// @brief Whether the actors always take their highest allowed output (their outputs are
  /// utilities, not the logits of a distribution to sample).
  /// @return true for greedy-only actors.
  [[nodiscard]] bool greedy_only() const noexcept { return greedy_only_; }
  /// @brief Makes the actors greedy-only (or not); saved with them.
  /// @param on Greedy-only.
  void set_greedy_only(bool on) noexcept { greedy_only_ = on; }
  /// @brief Width of the actors' GRU state.
  /// @return 0 for feed-forward actors.
  [[nodiscard]] std::size_t recurrent() const noexcept { return nets_.front().spec.recurrent; }
  /// @brief Marks every row of @p ws as starting an episode: the next act() gives each a zero
  /// entering state (no-op for feed-forward actors). A fresh workspace starts so too.
  /// @param ws The workspace.
  static void begin_episode(ActWorkspace& ws) { std::fill(ws.starting.begin(), ws.starting.end(), std::uint8_t{1}); }
  /// @brief Length of one network input.
  /// @return observation (+ agents).
  [[nodiscard]] std::size_t input_size() const noexcept {
    return spaces_.observation_size + (agent_id_ ? spaces_.agents : 0);
  }
  /// @brief Whether the actors can act for a team of any size: one shared network that
  /// sees no agent id, and the same actions for every agent (an agent's input and mask then
  /// do not depend on its index or the team's size).
  /// @return true if so.
  [[nodiscard]] bool serves_any_team() const noexcept {
    return share_ && !agent_id_ &&
           std::all_of(spaces_.action_counts.begin(), spaces_.action_counts.end(),
                       [&](std::size_t c) { return c == spaces_.action_counts.front(); });
  }
  /// @brief The same network acting for a team of @p agents agents (each with the common
  /// action count); every other part of the spaces stays.
  /// @param agents The team's size.
  /// @return The actors for that team: act() gives each of its rows what it gives a row of
  /// the same observation and mask here.
  /// @throws std::invalid_argument if the actors do not serve_any_team() or @p agents is 0.
  [[nodiscard]] Actors for_team(std::size_t agents) const {
    Actors out = *this;
    out.set_team(agents);
    return out;
  }
  /// @brief As for_team(), in place: these actors now act for a team of @p agents agents.
  /// @param agents The team's size.
  /// @throws std::invalid_argument as for_team() does (the actors are then unchanged).
  void set_team(std::size_t agents) {
    if (!serves_any_team() || agents == 0) {
      throw std::invalid_argument("Actors::for_team: " + std::to_string(agents) +
                                  " agents; only actors that share one network without agent ids, with the same "
                                  "actions for every agent, act for a team of another size");
    }
    spaces_.action_counts.assign(agents, spaces_.action_counts.front());
    spaces_.agents = agents;
  }
  /// @brief One network.
  /// @param group Its index.
  /// @return A reference to it.
  [[nodiscard]] nn::Mlp<float>& net(std::size_t group) { return nets_.at(group); }
  /// @brief One network.
  /// @param group Its index.
  /// @return A const reference to it.
  [[nodiscard]] const nn::Mlp<float>& net(std::size_t group) const { return nets_.at(group); }

  /// @brief Writes one agent's network input.
  /// @param observation The agent's observation.
  /// @param agent The agent.
  /// @param out Receives input_size() values.
  void write_input(std::span<const float> observation, std::size_t agent, float* out) const {
    out = std::copy(observation.begin(), observation.end(), out);
    if (agent_id_) {
      std::fill(out, out + spaces_.agents, 0.0f);
      out[agent] = 1.0f;
    }
  }

  /// @brief One agent's effective mask: the environment's flags (all allowed if empty)
  /// with actions at or beyond the agent's action count removed.
  /// @param agent The agent.
  /// @param environment_mask The environment's `action_width` flags, or empty.
  /// @param out Receives `action_width` flags.
  /// @throws std::invalid_argument if no action remains.
  void effective_mask(std::size_t agent, std::span<const std::uint8_t> environment_mask,
                      std::span<std::uint8_t> out) const {
    const std::size_t count = spaces_.action_counts[agent];
    bool any = false;
    for (std::size_t i = 0; i < spaces_.action_width; ++i) {
      out[i] = static_cast<std::uint8_t>(i < count && (environment_mask.empty() || environment_mask[i] != 0));
      any = any || out[i] != 0;
    }
    if (!any) throw std::invalid_argument("action mask of agent " + std::to_string(agent) + " allows no action");
  }

  /// @brief Chooses actions, each from its own agent's observation (decentralised execution).
  ///
  /// Row r is agent `r % agents` (one environment's agents, or several environments' agents
  /// one environment after another). Greedy mode takes the most likely allowed action;
  /// otherwise each row draws once from @p rng, in row order.
  /// @param observations `rows * observation_size` values, row-major.
  /// @param masks `rows * action_width` flags (non-zero = allowed), or empty for none.
  /// @param actions Receives one action per row.
  /// @param rng The generator (unused when greedy).
  /// @param greedy Take the most likely action instead of sampling.
  /// @param ws Buffers (grown if needed).
  /// @throws std::invalid_argument if a buffer has the wrong length or a mask allows nothing.
  void act(std::span<const float> observations, std::span<const std::uint8_t> masks, std::span<int> actions, Rng& rng,
           bool greedy, ActWorkspace& ws) const {
    const std::size_t obs = spaces_.observation_size;
    const std::size_t width = spaces_.action_width;
    const std::size_t rows = actions.size();
    if (observations.size() != rows * obs || rows % spaces_.agents != 0) {
      throw std::invalid_argument("Actors::act: " + std::to_string(observations.size()) + " observation values for " +
                                  std::to_string(rows) + " actions; expected " + std::to_string(obs) +
                                  " per action and a multiple of " + std::to_string(spaces_.agents) + " actions");
    }
    if (!masks.empty() && masks.size() != rows * width) {
      throw std::invalid_argument("Actors::act: expected " + std::to_string(rows * width) + " mask flags, got " +
                                  std::to_string(masks.size()));
    }
    reserve(ws, rows);
    for (std::size_t g = 0; g < groups(); ++g) {
      ws.rows.clear();
      for (std::size_t r = 0; r < rows; ++r) {
        if (group_of(r % spaces_.agents) == g) ws.rows.push_back(r);
      }
      const auto m = static_cast<Eigen::Index>(ws.rows.size());
      for (Eigen::Index j = 0; j < m; ++j) {
        const std::size_t r = ws.rows[static_cast<std::size_t>(j)];
        write_input(observations.subspan(r * obs, obs), r % spaces_.agents, ws.inputs.col(j).data());
      }
      const auto out = run(g, ws.rows, ws);
      for (Eigen::Index j = 0; j < m; ++j) ws.logits.col(static_cast<Eigen::Index>(ws.rows[static_cast<std::size_t>(j)])) = out.col(j);
    }
    for (std::size_t r = 0; r < rows; ++r) {
      effective_mask(r % spaces_.agents, masks.empty() ? masks : masks.subspan(r * width, width), ws.mask);
      const std::span<const float> z(ws.logits.col(static_cast<Eigen::Index>(r)).data(), width);
      if (greedy || greedy_only_) {
        actions[r] = nn::greedy<float>(z, ws.mask);
      } else {
        nn::masked_log_softmax<float>(z, ws.mask, ws.log_probs);
        actions[r] = nn::sample<float>(ws.log_probs, ws.mask, rng);
      }
    }
  }

  /// @brief One agent's action from its own observation alone: what runs on board one
  /// robot, without the other agents' observations. Gives the same action as act() gives
  /// that agent's row (greedy; sampled when @p rng is in the same state).
  /// @param agent The agent's index.
  /// @param observation Its `observation_size` values.
  /// @param mask Its `action_width` flags (non-zero = allowed), or empty for none.
  /// @param rng The generator (unused when greedy).
  /// @param greedy Take the most likely action instead of sampling.
  /// @param ws Buffers (grown if needed).
  /// @return The action.
  /// @throws std::invalid_argument for a bad agent index or buffer length, or a mask that allows nothing.
  [[nodiscard]] int act_agent(std::size_t agent, std::span<const float> observation, std::span<const std::uint8_t> mask,
                              Rng& rng, bool greedy, ActWorkspace& ws) const {
    const std::size_t width = spaces_.action_width;
    if (agent >= spaces_.agents || observation.size() != spaces_.observation_size ||
        (!mask.empty() && mask.size() != width)) {
      throw std::invalid_argument("Actors::act_agent: agent " + std::to_string(agent) + " of " +
                                  std::to_string(spaces_.agents) + " with " + std::to_string(observation.size()) +
                                  " observation values and " + std::to_string(mask.size()) + " mask flags; expected " +
                                  std::to_string(spaces_.observation_size) + " and " + std::to_string(width) +
                                  " (or none)");
    }
    reserve(ws, agent + 1);
    write_input(observation, agent, ws.inputs.col(0).data());
    ws.rows.assign(1, agent);
    const auto out = run(group_of(agent), ws.rows, ws);
    ws.logits.col(0) = out.col(0);
    effective_mask(agent, mask, ws.mask);
    const std::span<const float> z(ws.logits.col(0).data(), width);
    if (greedy || greedy_only_) return nn::greedy<float>(z, ws.mask);
    nn::masked_log_softmax<float>(z, ws.mask, ws.log_probs);
    return nn::sample<float>(ws.log_probs, ws.mask, rng);
  }

  /// @brief Stores the actors under "policy/": "policy/meta" (JSON: spaces, sharing,
  /// agent id, and `"greedy_only": true` for greedy-only actors) and each network as
  /// "policy/actor/<g>".
  /// @param archive The archive.
  void save(nn::Archive& archive) const {
    nlohmann::json meta = {{"spaces", to_json(spaces_)},
                           {"share_parameters", share_},
                           {"agent_id", agent_id_},
                           {"groups", groups()}};
    if (greedy_only_) meta["greedy_only"] = true;  // absent otherwise: files stay as they were
    archive.put_text("policy/meta", meta.dump());
    for (std::size_t g = 0; g < groups(); ++g) nn::save(archive, "policy/actor/" + std::to_string(g), nets_[g]);
  }

  /// @brief Reads actors stored by save() (from a policy file or a training checkpoint).
  /// @param archive The archive.
  /// @return The actors.
  /// @throws std::runtime_error naming the archive if it holds no policy or an inconsistent one.
  [[nodiscard]] static Actors load(const nn::Archive& archive) {
    if (!archive.contains("policy/meta")) archive.fail("holds no policy (missing section 'policy/meta')");
    try {
      const nlohmann::json meta = nlohmann::json::parse(archive.text("policy/meta"));
      const Spaces spaces = spaces_from_json(meta.at("spaces"));
      const bool share = meta.at("share_parameters").get<bool>();
      const bool id = meta.at("agent_id").get<bool>();
      const std::size_t groups = share ? 1 : spaces.agents;
      std::vector<nn::Mlp<float>> nets;
      for (std::size_t g = 0; g < groups; ++g) nets.push_back(nn::load_mlp(archive, "policy/actor/" + std::to_string(g)));
      Actors actors(spaces, share, id, std::move(nets));
      actors.set_greedy_only(meta.value("greedy_only", false));
      return actors;
    } catch (const nlohmann::json::exception& e) {
      archive.fail(std::string("section 'policy/meta': ") + e.what());
    } catch (const std::invalid_argument& e) {
      archive.fail(e.what());
    }
  }

  /// @brief Makes sure @p ws holds buffers for @p rows rows (and a state for each, kept
  /// where it exists already; a new row starts an episode).
  /// @param ws The workspace.
  /// @param rows The row count.
  void reserve(ActWorkspace& ws, std::size_t rows) const {
    const auto n = static_cast<Eigen::Index>(rows);
    if (ws.inputs.rows() != static_cast<Eigen::Index>(input_size()) || ws.inputs.cols() < n) {
      ws.inputs.resize(static_cast<Eigen::Index>(input_size()), n);
      ws.logits.resize(static_cast<Eigen::Index>(spaces_.action_width), n);
      ws.network.resize(nets_.front().spec, rows);
      ws.log_probs.resize(spaces_.action_width);
      ws.mask.resize(spaces_.action_width);
      ws.rows.reserve(rows);
    }
    const auto h = static_cast<Eigen::Index>(recurrent());
    if (h > 0 && (ws.memory.rows() != h || ws.memory.cols() < n)) {
      const Eigen::Index kept = ws.memory.rows() == h ? ws.memory.cols() : 0;
      if (kept == 0) ws.starting.clear();
      ws.memory.conservativeResize(h, n);
      ws.memory.rightCols(n - kept).setZero();
      ws.starting.resize(rows, 1);
      ws.entering.resize(h, n);
      ws.starts.resize(rows);
    }
  }

 private:
  // The network of group g on the first rows.size() input columns of ws: rows[j] is the row
  // (the memory column) of input column j.
  nn::Columns<float> run(std::size_t g, std::span<const std::size_t> rows, ActWorkspace& ws) const {
    const auto m = static_cast<Eigen::Index>(rows.size());
    if (recurrent() == 0) return nn::forward(nets_[g], ws.inputs.leftCols(m), ws.network);
    for (Eigen::Index j = 0; j < m; ++j) {
      const std::size_t r = rows[static_cast<std::size_t>(j)];
      ws.entering.col(j) = ws.memory.col(static_cast<Eigen::Index>(r));
      ws.starts[static_cast<std::size_t>(j)] = ws.starting[r];
    }
    const auto out = nn::forward(nets_[g], ws.inputs.leftCols(m), ws.network, ws.entering.leftCols(m),
                                 std::span<const std::uint8_t>(ws.starts).first(rows.size()));
    for (Eigen::Index j = 0; j < m; ++j) {
      const std::size_t r = rows[static_cast<std::size_t>(j)];
      ws.memory.col(static_cast<Eigen::Index>(r)) = ws.network.gru.outputs.col(j);
      ws.starting[r] = 0;
    }
    return out;
  }

  Spaces spaces_;
  bool share_ = true;
  bool agent_id_ = false;
  bool greedy_only_ = false;
  std::vector<nn::Mlp<float>> nets_;
};

}  // namespace decpomdp::ppo
