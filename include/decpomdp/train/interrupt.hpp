/// @file interrupt.hpp
/// @brief Ctrl-C (SIGINT) and SIGTERM turned into a flag that a training loop polls, so it
/// can save a checkpoint and stop cleanly. A second signal ends the process at once.
#pragma once

#include <atomic>
#include <csignal>

#include <signal.h>

namespace decpomdp::train {

/// @brief While alive, SIGINT and SIGTERM set a flag instead of ending the process.
///
/// Guards nest: the outermost installs the handlers and restores the previous ones when it
/// is destroyed. The first signal sets the flag; a second one restores the default action
/// and re-raises the signal (the process ends without saving).
class InterruptGuard {
 public:
  /// @brief Installs the handlers (if no guard is active) and clears the flag.
  InterruptGuard() {
    if (depth()++ == 0) {
      flag().store(0);
      struct sigaction action {};
      action.sa_handler = &InterruptGuard::handle;
      sigemptyset(&action.sa_mask);
      action.sa_flags = 0;
      sigaction(SIGINT, &action, &previous_int());
      sigaction(SIGTERM, &action, &previous_term());
    }
  }
  InterruptGuard(const InterruptGuard&) = delete;             ///< Not copyable.
  InterruptGuard& operator=(const InterruptGuard&) = delete;  ///< Not copyable.
  /// @brief Restores the previous handlers when the outermost guard ends.
  ~InterruptGuard() {
    if (--depth() == 0) {
      sigaction(SIGINT, &previous_int(), nullptr);
      sigaction(SIGTERM, &previous_term(), nullptr);
    }
  }

  /// @brief Whether a signal arrived since the outermost guard was created.
  /// @return true after SIGINT or SIGTERM.
  [[nodiscard]] static bool interrupted() noexcept { return flag().load() != 0; }

 private:
  static void handle(int signal) noexcept {
    if (flag().exchange(signal) != 0) {
      std::signal(signal, SIG_DFL);
      std::raise(signal);
    }
  }
  static std::atomic<int>& flag() noexcept {
    static std::atomic<int> f{0};
    return f;
  }
  // Atomic so that trainers on several threads may nest guards inside one that a caller
  // holds for all of them (smorphi compare).
  static std::atomic<int>& depth() noexcept {
    static std::atomic<int> d{0};
    return d;
  }
  static struct sigaction& previous_int() noexcept {
    static struct sigaction a {};
    return a;
  }
  static struct sigaction& previous_term() noexcept {
    static struct sigaction a {};
    return a;
  }
  static_assert(std::atomic<int>::is_always_lock_free, "a signal handler may only touch lock-free atomics");
};

}  // namespace decpomdp::train
