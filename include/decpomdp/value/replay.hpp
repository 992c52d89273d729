/// @file replay.hpp
/// @brief Whole episodes for off-policy value learning: what one episode holds, and a
/// replay buffer of the most recent ones that samples uniformly and saves with the state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/random.hpp"

namespace decpomdp::value {

/// @brief The sizes of one step of an episode.
struct StepShape {
  std::size_t agents = 0;       ///< agents
  std::size_t observation = 0;  ///< one agent's observation length
  std::size_t state = 0;        ///< global state length
  std::size_t actions = 0;      ///< mask width (the largest action count)
  /// @brief Shapes compare field by field.
  friend bool operator==(const StepShape&, const StepShape&) = default;
};

/// @brief One episode of T transitions: T + 1 observations, states and masks (the last
/// those the episode ended in), T joint actions and T team rewards.
struct Episode {
  std::vector<float> observations;   ///< (T + 1) x agents x observation
  std::vector<float> states;         ///< (T + 1) x state
  std::vector<std::uint8_t> masks;   ///< (T + 1) x agents x actions (the last: all allowed)
  std::vector<std::int32_t> actions;  ///< T x agents
  std::vector<float> rewards;        ///< T team rewards
  bool terminated = false;           ///< ended in a terminal state (else cut off: bootstrap from the last state)

  /// @brief Transitions held.
  /// @return T.
  [[nodiscard]] std::size_t length() const noexcept { return rewards.size(); }
  /// @brief Empties the episode.
  void clear() {
    observations.clear();
    states.clear();
    masks.clear();
    actions.clear();
    rewards.clear();
    terminated = false;
  }
};

/// @brief The most recent `capacity` episodes; a full buffer overwrites its oldest.
class EpisodeReplay {
 public:
  /// @brief An empty buffer.
  /// @param capacity Most episodes kept (positive).
  /// @param shape The step sizes every episode has.
  EpisodeReplay(std::size_t capacity, StepShape shape) : capacity_(capacity), shape_(shape) {
    if (capacity == 0) throw std::invalid_argument("EpisodeReplay: capacity must be positive");
  }

  /// @brief Episodes held.
  /// @return At most capacity().
  [[nodiscard]] std::size_t size() const noexcept { return episodes_.size(); }
  /// @brief Most episodes kept.
  /// @return The capacity.
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// @brief One episode.
  /// @param i Its index in [0, size()).
  /// @return The episode.
  [[nodiscard]] const Episode& operator[](std::size_t i) const { return episodes_.at(i); }

  /// @brief Adds an episode, replacing the oldest when full.
  /// @param episode A finished episode with the buffer's step shape.
  /// @throws std::invalid_argument if its arrays do not fit its length and the shape.
  void add(Episode episode) {
    check(episode);
    if (episodes_.size() < capacity_) {
      episodes_.push_back(std::move(episode));
    } else {
      episodes_[next_] = std::move(episode);
    }
    next_ = (next_ + 1) % capacity_;
  }

  /// @brief Draws episode indices uniformly, with replacement.
  /// @param count How many.
  /// @param rng The generator.
  /// @return The indices.
  [[nodiscard]] std::vector<std::size_t> sample(std::size_t count, Rng& rng) const {
    if (episodes_.empty()) throw std::logic_error("EpisodeReplay::sample: the buffer is empty");
    std::vector<std::size_t> picked(count);
    for (auto& i : picked) i = static_cast<std::size_t>(rng.uniform_int(episodes_.size()));
    return picked;
  }

  /// @brief Stores the buffer under @p prefix: lengths, ends, the write position and every
  /// array of every episode, concatenated.
  /// @param archive The archive.
  /// @param prefix The section prefix.
  void save(nn::Archive& archive, const std::string& prefix) const { save_episodes(archive, prefix, episodes_, next_); }

  /// @brief Reads a buffer stored by save() (same capacity and shape).
  /// @param archive The archive.
  /// @param prefix The section prefix.
  /// @throws std::runtime_error naming the archive if the stored buffer does not fit.
  void load(const nn::Archive& archive, const std::string& prefix) {
    episodes_ = load_episodes(archive, prefix, shape_, &next_);
    if (episodes_.size() > capacity_ || next_ >= capacity_) {
      archive.fail("replay buffer '" + prefix + "' holds " + std::to_string(episodes_.size()) +
                   " episodes for a capacity of " + std::to_string(capacity_));
    }
    for (const Episode& e : episodes_) check(e);
  }

  /// @brief Stores episodes (also unfinished ones) under @p prefix.
  /// @param archive The archive.
  /// @param prefix The section prefix.
  /// @param episodes The episodes.
  /// @param position A number stored beside them (the buffer's write position).
  static void save_episodes(nn::Archive& archive, const std::string& prefix, const std::vector<Episode>& episodes,
                            std::size_t position) {
    std::vector<std::uint64_t> head{episodes.size(), position};
    std::vector<std::uint64_t> lengths;
    std::vector<std::uint8_t> ends;
    Episode all;
    for (const Episode& e : episodes) {
      lengths.push_back(e.length());
      ends.push_back(static_cast<std::uint8_t>(e.terminated));
      all.observations.insert(all.observations.end(), e.observations.begin(), e.observations.end());
      all.states.insert(all.states.end(), e.states.begin(), e.states.end());
      all.masks.insert(all.masks.end(), e.masks.begin(), e.masks.end());
      all.actions.insert(all.actions.end(), e.actions.begin(), e.actions.end());
      all.rewards.insert(all.rewards.end(), e.rewards.begin(), e.rewards.end());
    }
    archive.put<std::uint64_t>(prefix + "/head", head);
    archive.put<std::uint64_t>(prefix + "/lengths", lengths);
    archive.put<std::uint8_t>(prefix + "/terminated", ends);
    archive.put<float>(prefix + "/observations", all.observations);
    archive.put<float>(prefix + "/states", all.states);
    archive.put<std::uint8_t>(prefix + "/masks", all.masks);
    archive.put<std::int32_t>(prefix + "/actions", all.actions);
    archive.put<float>(prefix + "/rewards", all.rewards);
  }

  /// @brief Reads episodes stored by save_episodes().
  /// @param archive The archive.
  /// @param prefix The section prefix.
  /// @param shape Their step shape.
  /// @param position Receives the number stored beside them.
  /// @return The episodes.
  /// @throws std::runtime_error naming the archive if the arrays do not fit the lengths.
  static std::vector<Episode> load_episodes(const nn::Archive& archive, const std::string& prefix,
                                            const StepShape& shape, std::size_t* position) {
    const auto head = archive.get<std::uint64_t>(prefix + "/head");
    const auto lengths = archive.get<std::uint64_t>(prefix + "/lengths");
    const auto ends = archive.get<std::uint8_t>(prefix + "/terminated");
    const auto observations = archive.get<float>(prefix + "/observations");
    const auto states = archive.get<float>(prefix + "/states");
    const auto masks = archive.get<std::uint8_t>(prefix + "/masks");
    const auto actions = archive.get<std::int32_t>(prefix + "/actions");
    const auto rewards = archive.get<float>(prefix + "/rewards");
    if (head.size() != 2 || lengths.size() != head[0] || ends.size() != head[0]) {
      archive.fail("episodes '" + prefix + "': the counts do not match");
    }
    std::size_t steps = 0;
    for (std::uint64_t t : lengths) steps += t;
    const std::size_t frames = steps + lengths.size();  // T + 1 per episode
    if (observations.size() != frames * shape.agents * shape.observation || states.size() != frames * shape.state ||
        masks.size() != frames * shape.agents * shape.actions || actions.size() != steps * shape.agents ||
        rewards.size() != steps) {
      archive.fail("episodes '" + prefix + "': the arrays do not fit " + std::to_string(lengths.size()) +
                   " episodes of " + std::to_string(steps) + " steps in all");
    }
    std::vector<Episode> out(lengths.size());
    std::size_t frame = 0, step = 0;
    const auto take = [](const auto& from, std::size_t begin, std::size_t count, auto& into) {
      into.assign(from.begin() + static_cast<std::ptrdiff_t>(begin), from.begin() + static_cast<std::ptrdiff_t>(begin + count));
    };
    for (std::size_t i = 0; i < out.size(); ++i) {
      const std::size_t t = lengths[i];
      Episode& e = out[i];
      take(observations, frame * shape.agents * shape.observation, (t + 1) * shape.agents * shape.observation,
           e.observations);
      take(states, frame * shape.state, (t + 1) * shape.state, e.states);
      take(masks, frame * shape.agents * shape.actions, (t + 1) * shape.agents * shape.actions, e.masks);
      take(actions, step * shape.agents, t * shape.agents, e.actions);
      take(rewards, step, t, e.rewards);
      e.terminated = ends[i] != 0;
      frame += t + 1;
      step += t;
    }
    *position = head[1];
    return out;
  }

 private:
  void check(const Episode& e) const {
    const std::size_t t = e.length();
    if (e.observations.size() != (t + 1) * shape_.agents * shape_.observation || e.states.size() != (t + 1) * shape_.state ||
        e.masks.size() != (t + 1) * shape_.agents * shape_.actions || e.actions.size() != t * shape_.agents) {
      throw std::invalid_argument("EpisodeReplay: an episode of " + std::to_string(t) +
                                  " steps whose arrays do not fit the step shape");
    }
  }

  std::size_t capacity_;
  StepShape shape_;
  std::vector<Episode> episodes_;
  std::size_t next_ = 0;  // where the next episode goes once full
};

}  // namespace decpomdp::value
