// smorphi: the command-line program of the Smorphi plugin (maps, evaluation, pictures, replays).
#include <exception>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "processes.hpp"

namespace {

std::string one_line(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  std::unique_ptr<program::Processes> processes;  // under mpirun: MPI, for train and compare
  try {
    processes = std::make_unique<program::Processes>(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "smorphi: error: " << e.what() << "\n";
    return 1;
  }
  CLI::App app{"smorphi: the Smorphi reconfigurable-robot coverage world (maps, evaluation, pictures, replays, training, comparisons)"};
  app.name("smorphi");
  app.require_subcommand(1);
  smorphi_cli::add_maps_command(app);
  smorphi_cli::add_eval_command(app);
  smorphi_cli::add_render_command(app);
  smorphi_cli::add_replay_command(app);
  smorphi_cli::add_train_command(app);
  smorphi_cli::add_compare_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "smorphi: error: " << one_line(e.what()) << " (see --help)\n";
    return e.get_exit_code() != 0 ? e.get_exit_code() : 2;
  } catch (const std::exception& e) {
    const auto& group = program::Processes::group();
    std::cerr << "smorphi: error" << (group.spread() ? " (rank " + std::to_string(group.rank()) + ")" : "") << ": "
              << one_line(e.what()) << "\n";
    program::Processes::end_all_after_error(1);
    return 1;
  }
  return smorphi_cli::exit_status();
}
