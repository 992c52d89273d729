// `dpomdp train`: MAPPO or IPPO on a .dpomdp problem sampled as an Environment, then the
// greedy policy read back as policy trees and evaluated exactly, next to the exact optimum;
// `dpomdp compare`: the same for several algorithms and seeds, with intervals.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dpomdp_train {

// The command line of `dpomdp train`.
struct TrainArgs {
  std::string file;                  // the .dpomdp file
  std::string algo = "mappo";        // mappo or ippo
  std::size_t horizon = 0;           // decision steps of an episode (the finite horizon)
  std::string memory = "last";       // what an agent observes: last (observation, step) or history
  std::uint64_t steps = 200000;      // training budget in joint steps
  std::uint64_t seed = 1;            // run seed
  std::size_t threads = 1;           // worker threads (the result does not depend on them)
  std::string preset = "default";    // starting hyperparameters (ppo::preset)
  std::vector<std::string> set;      // FIELD=VALUE overrides of the hyperparameters
  std::optional<double> discount;    // the file's discount unless given
  std::string out;                   // run folder (empty: write nothing)
  bool skip_optimum = false;         // do not run the exact solver
  bool json = false;                 // print JSON
  std::string (*format)(double) = nullptr;  // prints a value (the program's six decimals)
};

// Trains, prints the report; returns the exit status. Throws on bad input.
int train(const TrainArgs& args);

// The command line of `dpomdp compare`: every algorithm with seeds 1..seeds, each run as
// `train` would do it (into OUT/<algo>/seed-<s>), scored by the exact value of its greedy
// policy, beside the exact optimum.
struct CompareArgs {
  TrainArgs train;                 // the settings every run shares (algo, seed, out per run)
  std::vector<std::string> algos;  // mappo, ippo
  std::uint64_t seeds = 5;         // training seeds per algorithm
  std::string out;                 // comparison folder
};

// Trains and compares; writes OUT/compare.json, marl_eval.json, table.md, curves.svg and
// prints the table; returns the exit status. Throws on bad input.
int compare(const CompareArgs& args);

}  // namespace dpomdp_train
