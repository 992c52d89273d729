/// @file group.hpp
/// @brief The processes one run is spread over, as the learner and the environments see
/// them: a rank, a size and two collectives. Needs no MPI: a run in one process uses
/// solo(); `distributed/mpi.hpp` adapts an MPI communicator, and tests use threads.
///
/// A run spread over a Group keeps a full copy of its state on every process (networks,
/// optimiser moments, generators, the rollout) and splits only the work: each process steps
/// a block of the environments, evaluates a block of the inference chunks and computes a
/// block of each minibatch's gradient shards, and gather_all() hands every result to every
/// process. Each result is computed by the same code whoever computes it, and sums run in
/// the fixed order of a single process, so a run is the same, byte for byte, for any split
/// over processes and threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace decpomdp::distributed {

/// @brief A half-open range of item indices.
struct Block {
  std::size_t begin = 0;  ///< first item
  std::size_t end = 0;    ///< one past the last item

  /// @brief Items in the block.
  /// @return end - begin.
  [[nodiscard]] constexpr std::size_t size() const noexcept { return end - begin; }
  /// @brief Whether an item is in the block.
  /// @param i An item index.
  /// @return begin <= i < end.
  [[nodiscard]] constexpr bool contains(std::size_t i) const noexcept { return i >= begin && i < end; }
};

/// @brief The block of @p n items that process @p rank of @p size takes: contiguous, in rank
/// order, sizes differing by at most one.
/// @param n Items.
/// @param rank The process.
/// @param size Processes.
/// @return `[n * rank / size, n * (rank + 1) / size)`.
[[nodiscard]] constexpr Block block_of(std::size_t n, std::size_t rank, std::size_t size) noexcept {
  return {n * rank / size, n * (rank + 1) / size};
}

/// @brief Whether this process was started by an MPI launcher (`mpirun`, `mpiexec`, or
/// `srun` with PMI or PMIx), read from the launcher's environment variables: a program can
/// then initialise MPI, and otherwise run alone without it.
/// @return true if one of them is set.
[[nodiscard]] inline bool launched_by_mpi() noexcept {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(variable) != nullptr) return true;
  }
  return false;
}

/// @brief The processes of a run, ranked 0 to size() - 1. Every process must make the same
/// calls in the same order (they are collectives).
class Group {
 public:
  Group() = default;
  Group(const Group&) = delete;             ///< Not copyable.
  Group& operator=(const Group&) = delete;  ///< Not copyable.
  virtual ~Group() = default;

  /// @brief This process's rank.
  /// @return In [0, size()).
  [[nodiscard]] virtual std::size_t rank() const noexcept = 0;
  /// @brief Number of processes.
  /// @return At least 1.
  [[nodiscard]] virtual std::size_t size() const noexcept = 0;
  /// @brief All-gather in place: @p whole is the concatenation, in rank order, of every
  /// process's part (`counts[r]` bytes for rank r); this process's part is in place. On
  /// return every process holds every part.
  /// @param whole The buffer (the sum of @p counts bytes).
  /// @param counts Bytes of each rank's part.
  virtual void gather_all_bytes(std::span<std::byte> whole, std::span<const std::size_t> counts) = 0;
  /// @brief Copies @p data from process @p root to every process.
  /// @param data The bytes (the same length everywhere).
  /// @param root The rank that sends.
  virtual void broadcast_bytes(std::span<std::byte> data, std::size_t root) = 0;
  /// @brief Sends @p data to process @p to, which receives it with receive_bytes().
  /// @param data The bytes.
  /// @param to The receiving rank.
  virtual void send_bytes(std::span<const std::byte> data, std::size_t to) = 0;
  /// @brief Receives what process @p from sent with send_bytes() (messages between two
  /// processes arrive in the order they were sent).
  /// @param data Receives the bytes (the length that was sent).
  /// @param from The sending rank.
  virtual void receive_bytes(std::span<std::byte> data, std::size_t from) = 0;

  /// @brief Whether this run is spread over more than one process.
  /// @return size() > 1.
  [[nodiscard]] bool spread() const noexcept { return size() > 1; }
  /// @brief This process's block of @p n items (see block_of()).
  /// @param n Items.
  /// @return The block.
  [[nodiscard]] Block block(std::size_t n) const noexcept { return block_of(n, rank(), size()); }

  /// @brief All-gather of @p n items of @p width values each, laid out item by item in
  /// @p whole, each process holding block(n) of them: afterwards every process holds all.
  /// @tparam T A trivially copyable type.
  /// @param whole `n * width` values.
  /// @param n Items.
  /// @param width Values per item.
  template <class T>
  void gather_blocks(std::span<T> whole, std::size_t n, std::size_t width) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!spread()) return;
    counts_.resize(size());
    for (std::size_t r = 0; r < size(); ++r) counts_[r] = block_of(n, r, size()).size() * width * sizeof(T);
    gather_all_bytes(std::as_writable_bytes(whole.first(n * width)), counts_);
  }

  /// @brief As gather_blocks(), with the items split at given bounds: process r holds items
  /// `[bounds[r], bounds[r + 1])` of `[bounds[0], bounds[size()])`, which @p whole starts with.
  /// @tparam T A trivially copyable type.
  /// @param whole The items from `bounds[0]` on, `width` values each.
  /// @param bounds size() + 1 ascending item indices.
  /// @param width Values per item.
  template <class T>
  void gather_ranges(std::span<T> whole, std::span<const std::size_t> bounds, std::size_t width) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!spread()) return;
    counts_.resize(size());
    for (std::size_t r = 0; r < size(); ++r) counts_[r] = (bounds[r + 1] - bounds[r]) * width * sizeof(T);
    gather_all_bytes(std::as_writable_bytes(whole.first((bounds[size()] - bounds[0]) * width)), counts_);
  }

  /// @brief Whether any process says yes (every process gets the same answer).
  /// @param mine This process's answer.
  /// @return The OR over all processes.
  [[nodiscard]] bool any(bool mine) {
    if (!spread()) return mine;
    flags_.assign(size(), std::byte{0});
    flags_[rank()] = std::byte{mine ? std::uint8_t{1} : std::uint8_t{0}};
    gather_blocks(std::span<std::byte>(flags_), size(), 1);
    for (std::byte f : flags_) {
      if (f != std::byte{0}) return true;
    }
    return false;
  }

  /// @brief Copies a trivially copyable value from @p root to every process.
  /// @tparam T The type.
  /// @param value The value (overwritten on the other processes).
  /// @param root The rank that sends.
  template <class T>
  void broadcast(T& value, std::size_t root = 0) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (spread()) broadcast_bytes(std::as_writable_bytes(std::span<T, 1>(&value, 1)), root);
  }

 private:
  std::vector<std::size_t> counts_;  // reused, so a step allocates nothing
  std::vector<std::byte> flags_;
};

/// @brief One process alone: the collectives do nothing.
class Solo final : public Group {
 public:
  [[nodiscard]] std::size_t rank() const noexcept override { return 0; }
  [[nodiscard]] std::size_t size() const noexcept override { return 1; }
  void gather_all_bytes(std::span<std::byte> /*whole*/, std::span<const std::size_t> /*counts*/) override {}
  void broadcast_bytes(std::span<std::byte> /*data*/, std::size_t /*root*/) override {}
  void send_bytes(std::span<const std::byte> /*data*/, std::size_t /*to*/) override {
    throw std::logic_error("distributed::Solo: there is no other process to send to");
  }
  void receive_bytes(std::span<std::byte> /*data*/, std::size_t /*from*/) override {
    throw std::logic_error("distributed::Solo: there is no other process to receive from");
  }
};

/// @brief Runs @p work on this process; if it throws on any process, it throws on every one
/// (rather than the others waiting at their next collective for the one that left): a
/// process where it failed rethrows its own error, the others throw @p elsewhere.
/// @tparam Work Callable as `void()`.
/// @param group The processes (every one calls this).
/// @param work This process's part.
/// @param elsewhere The message of a process where the work did not fail.
template <class Work>
void together(Group& group, Work&& work, const char* elsewhere) {
  std::exception_ptr error;
  try {
    work();
  } catch (...) {
    error = std::current_exception();
  }
  if (!group.any(error != nullptr)) return;
  if (error) std::rethrow_exception(error);
  throw std::runtime_error(elsewhere);
}

/// @brief The group of a run that is not spread (shared; its collectives do nothing).
/// @return A Solo.
[[nodiscard]] inline Group& solo() {
  static Solo group;
  return group;
}

}  // namespace decpomdp::distributed
