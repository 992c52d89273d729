// The processes a program runs as: under an MPI launcher (mpirun, mpiexec, srun) and in a
// build with MPI (DECPOMDP_MPI), the job's ranks; otherwise this process alone.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <decpomdp/distributed/group.hpp>
#ifdef DECPOMDP_WITH_MPI
#include <decpomdp/distributed/mpi.hpp>
#endif

namespace program {

class Processes {
 public:
  // Initialises MPI when a launcher started this process; refuses one when this build
  // has no MPI (every rank would otherwise run the whole job and write the same files).
  Processes(int& argc, char**& argv) {
#ifdef DECPOMDP_WITH_MPI
    if (decpomdp::distributed::launched_by_mpi()) {
      session_ = std::make_unique<decpomdp::distributed::MpiSession>(argc, argv);
      group_ = std::make_unique<decpomdp::distributed::MpiGroup>();
    }
#else
    static_cast<void>(argc);
    static_cast<void>(argv);
    if (decpomdp::distributed::launched_by_mpi()) {
      throw std::runtime_error("started by an MPI launcher, but this build has no MPI (configure with "
                               "-DDECPOMDP_MPI=ON, with libopenmpi-dev installed)");
    }
#endif
    current() = this;
  }
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;
  ~Processes() { current() = nullptr; }

  // The program's processes (one, before a Processes exists).
  static decpomdp::distributed::Group& group() {
#ifdef DECPOMDP_WITH_MPI
    if (current() != nullptr && current()->group_) return *current()->group_;
#endif
    return decpomdp::distributed::solo();
  }

  // Every process's text on rank 0, in rank order (elsewhere empty); alone, just this one.
  static std::vector<std::string> gather_texts(const std::string& mine) {
#ifdef DECPOMDP_WITH_MPI
    if (current() != nullptr && current()->group_) return current()->group_->gather_texts(mine);
#endif
    return {mine};
  }

  // Waits for every process.
  static void barrier() {
#ifdef DECPOMDP_WITH_MPI
    if (current() != nullptr && current()->group_) current()->group_->barrier();
#endif
  }

  // After an error on one process of several: ends them all (the others would wait for
  // it). Alone: returns.
  static void end_all_after_error(int code) {
#ifdef DECPOMDP_WITH_MPI
    if (current() != nullptr && current()->group_ && current()->group_->spread()) current()->group_->abort(code);
#endif
    static_cast<void>(code);
  }

 private:
  static Processes*& current() {
    static Processes* p = nullptr;
    return p;
  }
#ifdef DECPOMDP_WITH_MPI
  std::unique_ptr<decpomdp::distributed::MpiSession> session_;  // declared first: finalised last
  std::unique_ptr<decpomdp::distributed::MpiGroup> group_;
#endif
};

}  // namespace program
