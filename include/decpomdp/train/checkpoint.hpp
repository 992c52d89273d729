/// @file checkpoint.hpp
/// @brief Checkpoint files of a training run: where they live, how the environments'
/// positions are stored in them, and finding the newest.
///
/// A checkpoint is an nn::Archive (format version, CRC-32 checksums, atomic write) holding
/// the learner's full state (ppo::PPO::write_state), the training environments' snapshot
/// ("env/..."), a fingerprint of their observations and states, and the trainer's own
/// counters ("trainer/meta"). Files are `<run>/checkpoints/iteration-<8 digits>.ckpt`.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "decpomdp/nn/serialize.hpp"
#include "decpomdp/random.hpp"
#include "decpomdp/vector_env.hpp"

namespace decpomdp::train {

/// @brief The file name of a checkpoint.
/// @param run_dir The run's output folder.
/// @param iteration Iterations completed when it was written.
/// @return `<run_dir>/checkpoints/iteration-<8 digits>.ckpt`.
[[nodiscard]] inline std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir,
                                                           std::uint64_t iteration) {
  char name[40];
  std::snprintf(name, sizeof name, "iteration-%08llu.ckpt", static_cast<unsigned long long>(iteration));
  return run_dir / "checkpoints" / name;
}

/// @brief The checkpoints in a run folder, oldest first.
/// @param run_dir The run's output folder.
/// @return (iteration, path) pairs sorted by iteration (empty if there are none).
[[nodiscard]] inline std::vector<std::pair<std::uint64_t, std::filesystem::path>> list_checkpoints(
    const std::filesystem::path& run_dir) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> out;
  const std::filesystem::path dir = run_dir / "checkpoints";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string_view prefix = "iteration-", suffix = ".ckpt";
    if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) || !name.ends_with(suffix)) continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 19 || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    out.emplace_back(std::stoull(digits), entry.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// @brief The run folder a resume names: the folder itself, or the run of a checkpoint file
/// (`<run>/checkpoints/iteration-....ckpt`, else the file's own folder).
/// @param run_dir_or_checkpoint A run folder or a checkpoint file.
/// @return The run folder.
[[nodiscard]] inline std::filesystem::path run_folder_of(const std::filesystem::path& run_dir_or_checkpoint) {
  if (std::filesystem::is_directory(run_dir_or_checkpoint)) return run_dir_or_checkpoint;
  const std::filesystem::path folder = run_dir_or_checkpoint.parent_path();
  return folder.filename() == "checkpoints" ? folder.parent_path() : folder;
}

/// @brief The newest checkpoint of a run folder.
/// @param run_dir The run's output folder.
/// @return Its path, or nothing if the folder holds none.
[[nodiscard]] inline std::optional<std::filesystem::path> latest_checkpoint(const std::filesystem::path& run_dir) {
  auto all = list_checkpoints(run_dir);
  if (all.empty()) return std::nullopt;
  return all.back().second;
}

/// @brief Deletes all but the newest checkpoints.
/// @param run_dir The run's output folder.
/// @param keep How many to keep (0 keeps all).
inline void prune_checkpoints(const std::filesystem::path& run_dir, std::uint64_t keep) {
  if (keep == 0) return;
  auto all = list_checkpoints(run_dir);
  while (all.size() > keep) {
    std::error_code ec;
    std::filesystem::remove(all.front().second, ec);
    all.erase(all.begin());
  }
}

/// @brief Stores a VectorEnv snapshot: "env/episodes_started", "env/running_return",
/// "env/action_counts" (actions per environment) and "env/actions" (all, concatenated).
/// @param archive The archive.
/// @param snap The snapshot.
/// @param prefix The sections' prefix instead of "env/" (for several VectorEnvs in one archive).
inline void save(nn::Archive& archive, const VectorEnvSnapshot& snap, const std::string& prefix = "env/") {
  archive.put<std::uint64_t>(prefix + "episodes_started", snap.episodes_started);
  archive.put<double>(prefix + "running_return", snap.running_return);
  std::vector<std::uint64_t> counts;
  std::vector<std::int32_t> actions;
  for (const auto& a : snap.actions) {
    counts.push_back(a.size());
    actions.insert(actions.end(), a.begin(), a.end());
  }
  archive.put<std::uint64_t>(prefix + "action_counts", counts);
  archive.put<std::int32_t>(prefix + "actions", actions);
}

/// @brief Reads a snapshot stored by save().
/// @param archive The archive.
/// @param prefix As given to save().
/// @return The snapshot.
/// @throws std::runtime_error naming the archive if the sections disagree.
[[nodiscard]] inline VectorEnvSnapshot load_snapshot(const nn::Archive& archive, const std::string& prefix = "env/") {
  VectorEnvSnapshot snap;
  snap.episodes_started = archive.get<std::uint64_t>(prefix + "episodes_started");
  snap.running_return = archive.get<double>(prefix + "running_return");
  const auto counts = archive.get<std::uint64_t>(prefix + "action_counts");
  const auto actions = archive.get<std::int32_t>(prefix + "actions");
  if (counts.size() != snap.episodes_started.size() || snap.running_return.size() != snap.episodes_started.size()) {
    archive.fail("the environment sections (" + prefix + ") disagree on the number of environments");
  }
  std::size_t at = 0;
  for (std::uint64_t c : counts) {
    if (actions.size() - at < c)
      archive.fail("section '" + prefix + "actions' is shorter than '" + prefix + "action_counts' says");
    snap.actions.emplace_back(actions.begin() + static_cast<std::ptrdiff_t>(at),
                              actions.begin() + static_cast<std::ptrdiff_t>(at + c));
    at += c;
  }
  if (at != actions.size())
    archive.fail("section '" + prefix + "actions' is longer than '" + prefix + "action_counts' says");
  return snap;
}

/// @brief A 64-bit fingerprint of float buffers (their exact bits), to check that restored
/// environments are where the checkpoint's were.
/// @param parts The buffers, in order.
/// @return The fingerprint.
[[nodiscard]] inline std::uint64_t fingerprint(std::initializer_list<std::span<const float>> parts) {
  std::uint64_t h = 0x84222325cbf29ce4ULL;
  for (const auto& part : parts) {
    for (float f : part) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, &f, sizeof bits);
      h = mix64(h ^ bits);
    }
    h = mix64(h ^ part.size());
  }
  return h;
}

}  // namespace decpomdp::train
