// K processes played by K threads of one process: a distributed::Group for tests of spread
// runs that need no MPI.
#pragma once

#include <algorithm>
#include <barrier>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <span>
#include <thread>
#include <utility>
#include <vector>

#include <decpomdp/distributed/group.hpp>

namespace testing {

class ThreadTeam {
 public:
  class Member final : public decpomdp::distributed::Group {
   public:
    Member(ThreadTeam& team, std::size_t rank) : team_(&team), rank_(rank) {}
    [[nodiscard]] std::size_t rank() const noexcept override { return rank_; }
    [[nodiscard]] std::size_t size() const noexcept override { return team_->size_; }
    void gather_all_bytes(std::span<std::byte> whole, std::span<const std::size_t> counts) override {
      const std::size_t offset = std::accumulate(counts.begin(), counts.begin() + static_cast<std::ptrdiff_t>(rank_),
                                                 std::size_t{0});
      team_->sync();
      if (rank_ == 0) team_->shared_.assign(whole.size(), std::byte{0});
      team_->sync();
      std::copy_n(whole.begin() + static_cast<std::ptrdiff_t>(offset), counts[rank_],
                  team_->shared_.begin() + static_cast<std::ptrdiff_t>(offset));
      team_->sync();
      std::copy(team_->shared_.begin(), team_->shared_.end(), whole.begin());
      team_->sync();
    }
    void broadcast_bytes(std::span<std::byte> data, std::size_t root) override {
      team_->sync();
      if (rank_ == root) team_->shared_.assign(data.begin(), data.end());
      team_->sync();
      std::copy(team_->shared_.begin(), team_->shared_.end(), data.begin());
      team_->sync();
    }

    void send_bytes(std::span<const std::byte> data, std::size_t to) override {
      const std::lock_guard lock(team_->mail_mutex_);
      team_->mail_[{rank_, to}].emplace_back(data.begin(), data.end());
      team_->mail_arrived_.notify_all();
    }
    void receive_bytes(std::span<std::byte> data, std::size_t from) override {
      std::unique_lock lock(team_->mail_mutex_);
      auto& queue = team_->mail_[{from, rank_}];
      team_->mail_arrived_.wait(lock, [&] { return !queue.empty(); });
      std::copy(queue.front().begin(), queue.front().end(), data.begin());
      queue.pop_front();
    }

   private:
    ThreadTeam* team_;
    std::size_t rank_;
  };

  explicit ThreadTeam(std::size_t size) : size_(size), barrier_(static_cast<std::ptrdiff_t>(size)) {}

  // Runs work(group) on every member, each on its own thread, and waits for all.
  void run(const std::function<void(decpomdp::distributed::Group&)>& work) {
    std::vector<std::unique_ptr<Member>> members;
    for (std::size_t r = 0; r < size_; ++r) members.push_back(std::make_unique<Member>(*this, r));
    std::vector<std::thread> threads;
    for (std::size_t r = 0; r < size_; ++r) threads.emplace_back([&, r] { work(*members[r]); });
    for (std::thread& t : threads) t.join();
  }

 private:
  void sync() { barrier_.arrive_and_wait(); }

  std::size_t size_;
  std::barrier<> barrier_;
  std::vector<std::byte> shared_;
  std::mutex mail_mutex_;
  std::condition_variable mail_arrived_;
  std::map<std::pair<std::size_t, std::size_t>, std::deque<std::vector<std::byte>>> mail_;  // (from, to)
};

}  // namespace testing
