#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include <catch2/catch.hpp>

#include "thread_team.hpp"

using decpomdp::distributed::Block;
using decpomdp::distributed::block_of;
using decpomdp::distributed::Group;
using testing::ThreadTeam;

TEST_CASE("Blocks tile the items in rank order, their sizes differing by at most one", "[distributed]") {
  for (std::size_t n : {0u, 1u, 5u, 7u, 64u}) {
    for (std::size_t size : {1u, 2u, 3u, 8u}) {
      std::size_t next = 0, smallest = n, largest = 0;
      for (std::size_t r = 0; r < size; ++r) {
        const Block b = block_of(n, r, size);
        CHECK(b.begin == next);
        next = b.end;
        smallest = std::min(smallest, b.size());
        largest = std::max(largest, b.size());
      }
      CHECK(next == n);
      CHECK(largest - smallest <= 1);
    }
  }
}

TEST_CASE("gather_blocks hands every process every block", "[distributed]") {
  constexpr std::size_t items = 7, width = 3;
  ThreadTeam team(3);
  std::vector<std::vector<int>> seen(3);
  team.run([&](Group& g) {
    std::vector<int> buffer(items * width, -1);
    const Block mine = g.block(items);
    for (std::size_t i = mine.begin * width; i < mine.end * width; ++i) buffer[i] = static_cast<int>(100 * g.rank() + i);
    g.gather_blocks(std::span<int>(buffer), items, width);
    seen[g.rank()] = buffer;
  });
  std::vector<int> expected;
  for (std::size_t i = 0; i < items * width; ++i) {
    std::size_t owner = 0;
    while (block_of(items, owner, 3).end * width <= i) ++owner;
    expected.push_back(static_cast<int>(100 * owner + i));
  }
  for (const auto& s : seen) CHECK(s == expected);
}

TEST_CASE("gather_ranges splits at the given bounds, an empty range included", "[distributed]") {
  const std::vector<std::size_t> bounds{2, 2, 5, 6};  // rank 0 holds nothing
  ThreadTeam team(3);
  std::vector<std::vector<float>> seen(3);
  team.run([&](Group& g) {
    std::vector<float> buffer(8, 0.0f);  // items 2..5 of width 2 start at buffer[0]
    for (std::size_t i = bounds[g.rank()]; i < bounds[g.rank() + 1]; ++i) {
      buffer[2 * (i - 2)] = static_cast<float>(i);
      buffer[2 * (i - 2) + 1] = static_cast<float>(g.rank());
    }
    g.gather_ranges(std::span<float>(buffer), bounds, 2);
    seen[g.rank()] = buffer;
  });
  const std::vector<float> expected{2, 1, 3, 1, 4, 1, 5, 2};
  for (const auto& s : seen) CHECK(s == expected);
}

TEST_CASE("any and broadcast agree on every process", "[distributed]") {
  ThreadTeam team(4);
  std::vector<int> yes(4), no(4), value(4);
  team.run([&](Group& g) {
    yes[g.rank()] = g.any(g.rank() == 2) ? 1 : 0;
    no[g.rank()] = g.any(false) ? 1 : 0;
    std::uint64_t v = 40 + g.rank();
    g.broadcast(v, 3);
    value[g.rank()] = static_cast<int>(v);
  });
  CHECK(yes == std::vector<int>{1, 1, 1, 1});
  CHECK(no == std::vector<int>{0, 0, 0, 0});
  CHECK(value == std::vector<int>{43, 43, 43, 43});
}

TEST_CASE("A process alone needs no collectives", "[distributed]") {
  Group& g = decpomdp::distributed::solo();
  CHECK(g.rank() == 0);
  CHECK(g.size() == 1);
  CHECK_FALSE(g.spread());
  CHECK(g.any(true));
  CHECK_FALSE(g.any(false));
  std::vector<int> buffer{1, 2, 3};
  g.gather_blocks(std::span<int>(buffer), 3, 1);
  CHECK(buffer == std::vector<int>{1, 2, 3});
}
