/// @file mpi.hpp
/// @brief The MPI side of distributed/group.hpp (link `decpomdp::mpi`; nothing else in the
/// library includes this file): a Group over an MPI communicator, with the collectives a
/// run needs (all-gather, broadcast, a fixed-order sum, gather to one rank), and the
/// initialisation of MPI for a program.
///
/// @code
/// decpomdp::distributed::MpiSession mpi(argc, argv);   // MPI_Init ... MPI_Finalize
/// decpomdp::distributed::MpiGroup world;              // MPI_COMM_WORLD
/// trainer.spread_over(world);                         // every rank, the same arguments
/// @endcode
///
/// Only the thread that initialised MPI calls it (MPI_THREAD_FUNNELED); a ThreadPool's
/// workers never do. MPI's default error handler is kept, so a failed call ends the job.
#pragma once

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "decpomdp/distributed/group.hpp"

namespace decpomdp::distributed {

/// @brief Initialises MPI for the life of this object (if nothing did before) and
/// finalises it at the end.
class MpiSession {
 public:
  /// @brief MPI_Init_thread with MPI_THREAD_FUNNELED.
  /// @param argc main()'s argument count.
  /// @param argv main()'s arguments.
  /// @throws std::runtime_error if MPI cannot give that thread level.
  MpiSession(int& argc, char**& argv) {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (initialised != 0) return;
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    owner_ = true;
    if (provided < MPI_THREAD_FUNNELED) throw std::runtime_error("MPI: the library does not offer MPI_THREAD_FUNNELED");
  }
  MpiSession(const MpiSession&) = delete;             ///< Not copyable.
  MpiSession& operator=(const MpiSession&) = delete;  ///< Not copyable.
  /// @brief MPI_Finalize, if this object initialised MPI.
  ~MpiSession() {
    if (owner_) MPI_Finalize();
  }

 private:
  bool owner_ = false;
};

/// @brief A Group over an MPI communicator (a duplicate, so its messages never meet the
/// caller's).
class MpiGroup final : public Group {
 public:
  /// @brief Duplicates @p comm.
  /// @param comm The processes (MPI_COMM_WORLD by default).
  explicit MpiGroup(MPI_Comm comm = MPI_COMM_WORLD) {
    MPI_Comm_dup(comm, &comm_);
    int r = 0, s = 0;
    MPI_Comm_rank(comm_, &r);
    MPI_Comm_size(comm_, &s);
    rank_ = static_cast<std::size_t>(r);
    size_ = static_cast<std::size_t>(s);
  }
  /// @brief Frees the duplicate.
  ~MpiGroup() override { MPI_Comm_free(&comm_); }

  [[nodiscard]] std::size_t rank() const noexcept override { return rank_; }
  [[nodiscard]] std::size_t size() const noexcept override { return size_; }

  void gather_all_bytes(std::span<std::byte> whole, std::span<const std::size_t> counts) override {
    counts_.resize(size_);
    displacements_.resize(size_);
    std::size_t offset = 0;
    for (std::size_t r = 0; r < size_; ++r) {
      counts_[r] = to_int(counts[r]);
      displacements_[r] = to_int(offset);
      offset += counts[r];
    }
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, whole.data(), counts_.data(), displacements_.data(), MPI_BYTE,
                   comm_);
  }

  void broadcast_bytes(std::span<std::byte> data, std::size_t root) override {
    MPI_Bcast(data.data(), to_int(data.size()), MPI_BYTE, static_cast<int>(root), comm_);
  }

  void send_bytes(std::span<const std::byte> data, std::size_t to) override {
    MPI_Send(data.data(), to_int(data.size()), MPI_BYTE, static_cast<int>(to), 0, comm_);
  }

  void receive_bytes(std::span<std::byte> data, std::size_t from) override {
    MPI_Recv(data.data(), to_int(data.size()), MPI_BYTE, static_cast<int>(from), 0, comm_, MPI_STATUS_IGNORE);
  }

  /// @brief Sums @p values over the processes, every process receiving the sum, added in
  /// rank order (rank 0's, then rank 1's, ...), so the result does not depend on how MPI
  /// would arrange a reduction.
  /// @param values The same length on every process; replaced by the sum.
  void sum_in_rank_order(std::span<float> values) {
    scratch_.resize(values.size() * size_);
    std::copy(values.begin(), values.end(), scratch_.begin() + static_cast<std::ptrdiff_t>(rank_ * values.size()));
    gather_blocks(std::span<float>(scratch_), size_, values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      float sum = 0.0f;
      for (std::size_t r = 0; r < size_; ++r) sum += scratch_[r * values.size() + i];
      values[i] = sum;
    }
  }

  /// @brief Gathers one text from every process on @p root, in rank order.
  /// @param mine This process's text.
  /// @param root The rank that receives.
  /// @return On @p root, every process's text; elsewhere empty.
  [[nodiscard]] std::vector<std::string> gather_texts(const std::string& mine, std::size_t root = 0) {
    const int length = to_int(mine.size());
    std::vector<int> lengths(size_);
    MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, static_cast<int>(root), comm_);
    std::vector<int> displacements(size_);
    std::size_t total = 0;
    for (std::size_t r = 0; r < size_ && rank_ == root; ++r) {
      displacements[r] = to_int(total);
      total += static_cast<std::size_t>(lengths[r]);
    }
    std::string all(total, '\0');
    MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), displacements.data(), MPI_CHAR,
                static_cast<int>(root), comm_);
    std::vector<std::string> texts;
    for (std::size_t r = 0; r < size_ && rank_ == root; ++r) {
      texts.push_back(all.substr(static_cast<std::size_t>(displacements[r]), static_cast<std::size_t>(lengths[r])));
    }
    return texts;
  }

  /// @brief Waits until every process has called it.
  void barrier() { MPI_Barrier(comm_); }

  /// @brief Ends every process of the job (for an error on one that the others would
  /// otherwise wait for).
  /// @param code The exit status.
  [[noreturn]] void abort(int code) {
    MPI_Abort(comm_, code);
    std::abort();
  }

 private:
  static int to_int(std::size_t n) {
    if (n > static_cast<std::size_t>(INT_MAX)) {
      throw std::length_error("MPI: a message of " + std::to_string(n) + " bytes is larger than MPI's int counts");
    }
    return static_cast<int>(n);
  }

  MPI_Comm comm_ = MPI_COMM_NULL;
  std::size_t rank_ = 0;
  std::size_t size_ = 1;
  std::vector<int> counts_;
  std::vector<int> displacements_;
  std::vector<float> scratch_;
};

}  // namespace decpomdp::distributed
