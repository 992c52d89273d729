// A run killed at any write and resumed leaves the same files as an uninterrupted one.
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include <catch2/catch.hpp>

#include "common.hpp"

using namespace testing;
namespace train = decpomdp::train;
namespace io = decpomdp::io;
using decpomdp::Budget;

namespace {

constexpr std::uint64_t budget = 2048;  // 8 iterations: evaluations and checkpoints every 2

train::Options crash_options(const fs::path& dir) {
  train::Options o = small_options(dir);
  o.overwrite = true;  // a run killed before its first checkpoint starts again
  return o;
}

// Continues the run in `dir` as a user would after a kill: resume from the newest
// checkpoint, or start afresh where there is none.
void continue_run(const fs::path& dir) {
  auto trainer = goals_trainer(crash_options(dir));
  if (train::latest_checkpoint(dir)) trainer.resume(dir);
  trainer.run(Budget{budget});
}

// Runs `work` in a forked child that stops dead at the library's `stop_at`-th write event
// (io::write_observer), as kill -9 would: no destructor runs, nothing buffered is flushed.
// Returns whether the child stopped there (false: `work` finished first).
bool killed_at(std::size_t stop_at, const std::function<void()>& work) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::size_t events = 0;
    io::write_observer() = [&](const fs::path&, io::WriteStage) {
      if (++events == stop_at) ::_exit(3);
    };
    try {
      work();
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) != 2);
  return WEXITSTATUS(status) == 3;
}

// What a run leaves that must not depend on kills: every file's bytes, summary.json without
// its wall time, the names of the checkpoints (their bytes hold the wall time too) and
// timing.csv's row count.
std::map<std::string, std::string> outputs(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const char* name : {"config.json", "progress.csv", "policy.ckpt", "policy-best.ckpt"}) {
    files[name] = read_text(dir / name);
  }
  nlohmann::json summary = nlohmann::json::parse(read_text(dir / "summary.json"));
  summary.erase("wall_seconds");
  files["summary.json"] = summary.dump();
  files["timing.csv rows"] = std::to_string(count_lines(read_text(dir / "timing.csv")));
  for (const auto& entry : fs::directory_iterator(dir)) {
    files["in the folder: " + entry.path().filename().string()] = "";
  }
  for (const auto& entry : fs::directory_iterator(dir / "checkpoints")) {
    files["checkpoint " + entry.path().filename().string()] = "";
  }
  return files;
}

// The outputs that differ (or are missing on one side), by name.
std::string differences(const std::map<std::string, std::string>& got, const std::map<std::string, std::string>& want) {
  std::string out;
  for (const auto& [name, text] : want) {
    const auto it = got.find(name);
    if (it == got.end()) out += " missing " + name + ";";
    else if (it->second != text) out += " other " + name + ";";
  }
  for (const auto& [name, text] : got) {
    if (want.count(name) == 0) out += " extra " + name + ";";
  }
  return out;
}

}  // namespace

TEST_CASE("A run killed at any write and resumed writes what an uninterrupted run writes", "[train][crash]") {
  const fs::path dir = fresh_dir("crash");
  std::size_t events = 0;
  io::write_observer() = [&](const fs::path&, io::WriteStage) { ++events; };
  goals_trainer(crash_options(dir)).run(Budget{budget});
  io::write_observer() = nullptr;
  const auto reference = outputs(dir);
  REQUIRE(reference.at("policy-best.ckpt").size() > 0);
  REQUIRE(events > 30);

  for (std::size_t kill = 1; kill <= events; ++kill) {
    CAPTURE(kill);
    fs::remove_all(dir);
    REQUIRE(killed_at(kill, [&] { goals_trainer(crash_options(dir)).run(Budget{budget}); }));
    // The first continuation is killed too, early, where it trims the logs and starts over.
    killed_at(1 + kill % 4, [&] { continue_run(dir); });
    continue_run(dir);
    const std::string differ = differences(outputs(dir), reference);
    CHECK(differ == "");
  }
  fs::remove_all(dir);
}
