// The subcommands of the `smorphi` program. Each lives in its own file and registers itself
// on the application; a callback that fails throws, and main() prints a one-line error.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <decpomdp/distributed/group.hpp>

#include "whole_number.hpp"

#include <decpomdp/smorphi/controller.hpp>
#include <decpomdp/smorphi/robot.hpp>
#include <decpomdp/smorphi/shapes.hpp>
#include <decpomdp/smorphi/world.hpp>

#ifndef DECPOMDP_SMORPHI_MAPS
#define DECPOMDP_SMORPHI_MAPS "plugins/smorphi/maps"
#endif
#ifndef DECPOMDP_SMORPHI_INSTALLED_MAPS
#define DECPOMDP_SMORPHI_INSTALLED_MAPS "../share/decpomdp/smorphi/maps"
#endif

namespace smorphi_cli {

/// The shipped maps' folder (train/, test/, validation/, compare/): the installed one
/// beside the program (DECPOMDP_SMORPHI_INSTALLED_MAPS, relative to the program's folder)
/// when the program runs from an installation, else the source folder it was built from.
inline std::string default_maps_dir() {
  static const std::string dir = [] {
    std::error_code ec;
    const std::filesystem::path program = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const std::filesystem::path installed = program.parent_path() / DECPOMDP_SMORPHI_INSTALLED_MAPS;
      if (std::filesystem::is_directory(installed / "train", ec)) return installed.lexically_normal().string();
    }
    return std::string(DECPOMDP_SMORPHI_MAPS);
  }();
  return dir;
}

/// The program's exit status when a command finishes without an error: 0, or 130 (as for
/// SIGINT) when a training run was interrupted and saved.
inline int& exit_status() {
  static int status = 0;
  return status;
}

using decpomdp_tools::whole_number;

/// A user error (bad value, unreadable file): printed as one line, exit status 1.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};


/// The robots of `--fixed-shapes`: a comma-separated list with one shape name per robot
/// (`-` for a reconfigurable one); empty: all reconfigurable. Throws UsageError naming the
/// bad entry.
std::vector<decpomdp::smorphi::RobotOptions> parse_fixed_shapes(const std::string& list, std::size_t agents,
                                                                const decpomdp::smorphi::ShapeSet& shapes);

/// Registers `--shapes FILE` (a shape file, docs/smorphi.md): the file is read as the flag
/// is parsed, into @p shapes, so a bad file is refused before the command runs.
void add_shapes_flag(CLI::App& command, decpomdp::smorphi::ShapeSet& shapes);

/// The shape names of a set, `O, I`, for messages.
std::string shape_names(const decpomdp::smorphi::ShapeSet& shapes);

/// The world settings that `smorphi train`, `eval` and `compare` share.
struct WorldFlags {
  /// `--shapes FILE`: the robots' shapes and transitions (default: the paper's O/I set).
  decpomdp::smorphi::ShapeSet shapes = decpomdp::smorphi::ShapeSet::smorphi();
  std::size_t agents = 2;
  std::string fixed_shapes;  ///< `--fixed-shapes`: see parse_fixed_shapes()
  bool mask = false;         ///< the knowledge mask
  bool oracle_mask = false;  ///< the true-state mask (an ablation)
  bool next_step = false;    ///< observations hold the planned action (an extension)
  bool share_shapes = false; ///< robots share and observe each other's shapes (an extension)
  bool give_way = false;     ///< the next-step plans give way by robot index (an extension)
  bool make_way = false;     ///< with give_way, they also make way (an extension)
  std::size_t neighbours = 0; ///< `--neighbours K`: the team-invariant observation of the K nearest robots (0: the paper's)
  std::optional<std::size_t> dynamic;
  std::optional<int> max_steps;
  int window = 6;
};

/// Registers the world flags (all of WorldFlags but `agents`, `--shapes` included) on a
/// command, once for all commands.
void add_world_flags(CLI::App& command, WorldFlags& flags);

/// The world configuration these flags describe (on maps of the flags' shapes). Throws
/// UsageError on a bad `--fixed-shapes`, a `--give-way` without `--next-step --share-shapes` or
/// a `--make-way` without `--give-way`.
decpomdp::smorphi::WorldConfig world_config(const WorldFlags& flags);

/// The baseline planner of a name (random, greedy or plan) for the world of the flags.
/// Throws UsageError, naming the option, on an unknown name or "plan" without `--next-step`.
std::unique_ptr<decpomdp::smorphi::Controller> make_baseline(const std::string& name, const WorldFlags& flags,
                                                             const std::string& option);

/// What a policy needs of the world, as the policy file and config.json record it: mask
/// mode, window, next-step and shared-shapes options, robots, fixed shapes, the shape
/// names and, for a set other than the paper's, the whole set (`shape_set`, in the shape
/// file format).
nlohmann::json world_options_json(const WorldFlags& flags);

/// Takes the world a policy was trained in, as its file records it (@p trained: the policy's
/// `environment`), into @p flags: a world flag that @p command was not given takes the
/// policy's value, one it was given must agree with it (else UsageError naming @p file, the
/// flag and both values). A policy of the team-invariant layout keeps a given `--agents`.
void adopt_policy_world(const nlohmann::json& trained, const CLI::App& command, const std::string& file,
                        WorldFlags& flags);

/// A map to evaluate on and its name in reports.
struct NamedMap {
  std::string name;
  std::shared_ptr<const decpomdp::smorphi::MapData> data;
};

/// The unsigned decimal numbers of @p text separated by @p separator (`13:1001:20`), or
/// nothing if an item is empty (a leading or trailing separator included), holds anything
/// but digits or has more than 18 digits.
std::optional<std::vector<std::uint64_t>> split_numbers(const std::string& text, char separator);

/// `SIZE:FIRST:COUNT`: the generator's SIZE x SIZE maps of seeds FIRST..FIRST+COUNT-1, named
/// `generated:SIZE:SEED`, analysed for @p shapes. Throws UsageError (naming @p flag) on a bad spec.
std::vector<NamedMap> generated_maps(const std::string& spec, const std::string& flag,
                                     const decpomdp::smorphi::ShapeSet& shapes);

/// The settings of one training run: `smorphi train`'s options.
struct TrainOptions : WorldFlags {
  std::string map;  ///< one map instead of the training maps of `size`
  int size = 13;
  bool generated = false;  ///< a fresh generated map of `size` per episode instead of the training maps
  std::string maps_dir = default_maps_dir();
  std::string algo = "mappo";
  std::string preset = "coverage";
  std::vector<std::string> set;  ///< FIELD=VALUE overrides of the preset
  std::uint64_t steps = 2'000'000;
  double time_limit = 0.0;  ///< seconds; 0: none
  std::size_t threads = 2;
  std::uint64_t seed = 1;
  std::uint64_t eval_interval = 10;
  std::uint64_t eval_episodes = 2;
  std::uint64_t checkpoint_interval = 10;  ///< iterations between checkpoints (0: at the end only)
  std::size_t imitate = 0;            ///< DAgger rounds from the teacher before PPO (0: none)
  std::string teacher = "greedy";     ///< who labels the DAgger rounds: greedy (the planner) or plans (the team's)
  std::size_t imitate_episodes = 32;  ///< episodes per DAgger round
  std::size_t imitate_epochs = 10;    ///< behaviour-cloning epochs after each round
  std::size_t imitate_replay = 0;     ///< rounds' worth of samples per epoch (0: all rounds' samples)
  double imitate_reconfigure_weight = 1.0;  ///< weight of the reconfiguration labels in each fit
  std::string mix;                    ///< `--mix SIZE:ROBOTS,...`: one policy trained over generated maps of several settings
  std::string mix_schedule = "interleaved";  ///< how DAgger rounds use the --mix settings: interleaved or stages
  std::string start_from;             ///< `--start-from POLICY`: PPO starts from this policy file's actors
  std::string out;
  std::string resume;  ///< run folder or checkpoint to continue
  bool overwrite = false;
  bool quiet = false;
};

/// Registers --imitate, --imitate-episodes, --imitate-epochs, --imitate-replay,
/// --imitate-reconfigure-weight and --teacher (DAgger before PPO), shared by `train` and `compare`.
void add_imitation_flags(CLI::App& command, TrainOptions& options);

/// Registers --checkpoint-interval, shared by `train` and `compare`.
void add_checkpoint_flag(CLI::App& command, TrainOptions& options);

/// The hyperparameters a run folder's config.json records for @p algo, where a field added
/// since it was written takes its default (the behaviour the run had); null if it records none.
nlohmann::json recorded_config(const std::string& algo, const nlohmann::json& recorded);

/// One (map size, robot count) of `--mix`.
struct TeamSetting {
  int size = 13;
  std::size_t robots = 2;
};

/// The settings of `--mix SIZE:ROBOTS,...` (e.g. `13:2,16:3,18:4,20:5`). Throws UsageError
/// naming the bad entry.
std::vector<TeamSetting> parse_mix(const std::string& list);

/// How a training run ended.
struct TrainResult {
  std::string status;  ///< "completed" or "interrupted"
  std::uint64_t timesteps = 0;
  double wall_seconds = 0.0;
  std::filesystem::path policy;       ///< the last policy
  std::filesystem::path policy_best;  ///< the best evaluation's policy
  std::string report;                 ///< the lines `smorphi train` prints at the end
};

/// What defines a run's results, as its config.json records it: algorithm, seed,
/// hyperparameters and the world ("smorphi" section). Throws UsageError on a bad preset
/// or --set.
nlohmann::json run_description(const TrainOptions& o);

/// Trains a team (see train_command.cpp) and writes the run folder; prints progress lines
/// on standard error unless `quiet`. Spread over @p group (every process calling it alike),
/// each process takes its share of the workers and rank 0 writes the folder and prints.
TrainResult train_team(const TrainOptions& o, decpomdp::distributed::Group& group = decpomdp::distributed::solo());

/// `smorphi maps check` and `smorphi maps generate`.
void add_maps_command(CLI::App& app);
/// `smorphi eval`.
void add_eval_command(CLI::App& app);
/// `smorphi render`.
void add_render_command(CLI::App& app);
/// `smorphi replay`.
void add_replay_command(CLI::App& app);
/// `smorphi train`.
void add_train_command(CLI::App& app);
/// `smorphi compare`.
void add_compare_command(CLI::App& app);

}  // namespace smorphi_cli
