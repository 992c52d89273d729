// Run under mpirun: MpiGroup's collectives, and a Trainer spread over the ranks equals the
// same run in one process (which every rank also trains alone first). Exits non-zero on
// any rank where a check fails.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <decpomdp/distributed/mpi.hpp>
#include <decpomdp/mappo.hpp>

#include "common.hpp"
#include "tasks.hpp"

namespace {

int failures = 0;

void check(bool ok, const std::string& what, std::size_t rank) {
  if (ok) return;
  std::fprintf(stderr, "rank %zu: FAILED: %s\n", rank, what.c_str());
  ++failures;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace decpomdp::distributed;
  MpiSession session(argc, argv);
  MpiGroup g;
  const std::size_t rank = g.rank(), size = g.size();
  check(size >= 2, "needs at least 2 ranks", rank);

  std::vector<int> items(10 * 2, -1);
  const Block mine = g.block(10);
  for (std::size_t i = mine.begin * 2; i < mine.end * 2; ++i) items[i] = static_cast<int>(i);
  g.gather_blocks(std::span<int>(items), 10, 2);
  for (std::size_t i = 0; i < items.size(); ++i) check(items[i] == static_cast<int>(i), "gather_blocks", rank);

  check(g.any(rank == size - 1), "any (yes)", rank);
  check(!g.any(false), "any (no)", rank);
  double value = rank == 1 ? 2.5 : 0.0;
  g.broadcast(value, 1);
  check(value == 2.5, "broadcast", rank);

  // Rank order: ((1e8 + 1) + 1) ... in float, which a tree reduction may sum otherwise.
  std::vector<float> sum{rank == 0 ? 1e8f : 1.0f, static_cast<float>(rank)};
  g.sum_in_rank_order(sum);
  float expected = 1e8f, ranks = 0.0f;
  for (std::size_t r = 1; r < size; ++r) {
    expected += 1.0f;
    ranks += static_cast<float>(r);
  }
  check(sum[0] == expected && sum[1] == ranks, "sum_in_rank_order", rank);

  const std::vector<std::string> texts = g.gather_texts(std::string(rank + 1, static_cast<char>('a' + rank)));
  if (rank == 0) {
    check(texts.size() == size, "gather_texts size", rank);
    for (std::size_t r = 0; r < texts.size(); ++r) check(texts[r] == std::string(r + 1, static_cast<char>('a' + r)), "gather_texts", rank);
  } else {
    check(texts.empty(), "gather_texts elsewhere", rank);
  }

  // A Trainer spread over the ranks against the same run alone.
  namespace fs = std::filesystem;
  const fs::path alone_dir = testing::fresh_dir("mpi_alone_" + std::to_string(rank));
  auto alone = testing::goals_trainer(testing::small_options(alone_dir, 1, 2));
  alone.run(decpomdp::Budget{2048});
  const fs::path spread_dir = fs::temp_directory_path() / "decpomdp_mpi_spread";
  if (rank == 0) fs::remove_all(spread_dir);
  g.barrier();
  auto spread = testing::goals_trainer(testing::small_options(spread_dir, 1, 1));
  spread.spread_over(g);
  spread.run(decpomdp::Budget{2048});
  check(spread.learner().actors().net(0).parameters == alone.learner().actors().net(0).parameters, "actor", rank);
  check(spread.learner().critic(0).parameters == alone.learner().critic(0).parameters, "critic", rank);
  if (rank == 0) {
    check(testing::read_text(spread_dir / "progress.csv") == testing::read_text(alone_dir / "progress.csv"), "progress.csv", rank);
    check(testing::read_text(spread_dir / "policy.ckpt") == testing::read_text(alone_dir / "policy.ckpt"), "policy.ckpt", rank);
    fs::remove_all(spread_dir);
  }
  fs::remove_all(alone_dir);

  const bool failed = g.any(failures > 0);
  if (rank == 0) std::printf(failed ? "mpi group: FAILED\n" : "mpi group: all checks passed on %zu ranks\n", size);
  return failed ? 1 : 0;
}
