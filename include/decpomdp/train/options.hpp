/// @file options.hpp
/// @brief How a training run is executed (as opposed to what it learns, ppo::Config):
/// seed, threads, output folder, evaluation, checkpoints and progress display, as one
/// Boost.Hana-reflected struct.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include <boost/hana/adapt_struct.hpp>

#include "decpomdp/reflect.hpp"

namespace decpomdp::train {

/// @brief How progress is shown on standard error.
enum class ProgressMode : std::uint8_t {
  automatic,  ///< a progress bar on a terminal, plain lines otherwise ("auto")
  bar,        ///< a progress bar redrawn in place ("bar")
  lines,      ///< a log line now and then ("lines")
  none,       ///< nothing ("none")
};

/// @brief The name of a progress mode.
/// @param m The mode.
/// @return "auto", "bar", "lines" or "none".
[[nodiscard]] constexpr std::string_view to_string(ProgressMode m) noexcept {
  switch (m) {
    case ProgressMode::automatic: return "auto";
    case ProgressMode::bar: return "bar";
    case ProgressMode::lines: return "lines";
    case ProgressMode::none: return "none";
  }
  return "auto";
}

/// @brief Reads a progress mode from its name.
/// @param text "auto", "bar", "lines" or "none".
/// @param out Receives the mode.
/// @return false for any other text.
[[nodiscard]] constexpr bool from_string(std::string_view text, ProgressMode& out) noexcept {
  for (ProgressMode m : {ProgressMode::automatic, ProgressMode::bar, ProgressMode::lines, ProgressMode::none}) {
    if (text == to_string(m)) {
      out = m;
      return true;
    }
  }
  return false;
}

/// @brief How a training run is executed. None of these change what is learned: the same
/// seed gives the same networks and the same `progress.csv` with any thread count,
/// evaluation or checkpoint settings (evaluation columns aside).
struct Options {
  std::uint64_t seed = 1;                 ///< run seed (initialisation, sampling, shuffling, episode seeds)
  std::size_t threads = 1;                ///< worker threads (0 = one per hardware thread)
  std::string output_dir = "runs/run";    ///< where the run's files go (empty: write nothing)
  std::uint64_t eval_interval = 10;       ///< evaluate every this many iterations (0 = only at the end)
  std::uint64_t eval_episodes = 10;       ///< episodes per evaluation environment, per mode
  std::uint64_t eval_seed = 0;            ///< root of the evaluation episodes' seeds (independent of `seed`)
  std::uint64_t eval_max_steps = 100000;  ///< an evaluation episode longer than this is an error
  std::uint64_t checkpoint_interval = 10; ///< checkpoint every this many iterations (0 = only at the end)
  std::uint64_t keep_checkpoints = 3;     ///< newest checkpoints kept (0 = all)
  /// Learner states of at most this many bytes are copied at every iteration's end, so that
  /// an interrupt can drop a half-done iteration; a larger one (a value learner's replay
  /// buffer) is taken only when a checkpoint needs it, and an interrupt waits for the
  /// iteration's end
  std::uint64_t copied_state_limit = std::uint64_t{64} << 20U;
  ProgressMode progress = ProgressMode::automatic;  ///< progress display
  bool overwrite = false;                 ///< start afresh in an output folder that holds a run

  /// @brief One help line per field, in field order.
  static constexpr std::array<reflect::Help, 12> help{{
      {"seed", "run seed: initialisation, sampling, shuffling and training episode seeds"},
      {"threads", "worker threads (0 = one per hardware thread); results do not depend on it"},
      {"output_dir", "folder for config.json, progress.csv, timing.csv, summary.json, checkpoints/ and policy.ckpt (empty: write nothing)"},
      {"eval_interval", "evaluate every this many iterations (0 = only at the end)"},
      {"eval_episodes", "episodes per evaluation environment, for each of greedy and sampled"},
      {"eval_seed", "root of the evaluation episodes' seeds, the same for every evaluation"},
      {"eval_max_steps", "an evaluation episode longer than this is an error"},
      {"checkpoint_interval", "write a checkpoint every this many iterations (0 = only at the end)"},
      {"keep_checkpoints", "newest checkpoints kept on disk (0 = all)"},
      {"copied_state_limit", "bytes of learner state copied at every iteration's end; a larger state waits for the iteration's end on an interrupt"},
      {"progress", "progress display: auto, bar, lines or none"},
      {"overwrite", "start afresh in an output folder that already holds a run"},
  }};
};

}  // namespace decpomdp::train

/// @cond ADAPTATION
BOOST_HANA_ADAPT_STRUCT(decpomdp::train::Options, seed, threads, output_dir, eval_interval, eval_episodes, eval_seed,
                        eval_max_steps, checkpoint_interval, keep_checkpoints, copied_state_limit, progress,
                        overwrite);
/// @endcond

namespace decpomdp::train {
static_assert(reflect::help_matches<Options>(), "Options::help must list every field once, in order");
}  // namespace decpomdp::train
