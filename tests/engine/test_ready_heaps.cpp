// The flow graph's ready heaps hand out work in the frame's refinement order, and a thief takes
// the most urgent item any other thread holds.
#include <catch2/catch.hpp>

#include <atomic>
#include <random>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include "schedule/ready_heaps.hpp"

using tilecast::detail::costClassOf;
using tilecast::detail::ReadyHeaps;
using tilecast::detail::ReadyItem;

TEST_CASE("a heap pops coarser levels first, then the costlier, then row-major", "[engine][scheduler]") {
  ReadyHeaps heaps(1);
  std::mt19937 random(7);
  std::vector<ReadyItem> items;
  for (int tile = 0; tile < 200; ++tile)
    items.push_back({tile, int(random() % 4), costClassOf(random() % 100000)});
  for (const ReadyItem& item : items) heaps.push(0, item);
  auto key = [](const ReadyItem& i) { return std::tuple(i.level, -i.costClass, i.tile); };
  std::vector<ReadyItem> popped;
  while (auto item = heaps.popOwn(0)) popped.push_back(*item);
  REQUIRE(popped.size() == items.size());
  for (std::size_t i = 1; i < popped.size(); ++i) CHECK(key(popped[i - 1]) < key(popped[i]));
  CHECK_FALSE(heaps.anyReady());
}

TEST_CASE("cost classes are quarter-octaves of the sample count", "[engine][scheduler]") {
  CHECK(costClassOf(0) == 0);
  CHECK(costClassOf(1) == 4);   // log2(2) = 1
  CHECK(costClassOf(3) == 8);   // log2(4) = 2
  CHECK(costClassOf(1000) > costClassOf(700));
  CHECK(costClassOf(1100) == costClassOf(1200));  // within one quarter-octave
  for (std::uint64_t n = 2; n < (1u << 30); n *= 2) CHECK(costClassOf(4 * n - 1) == costClassOf(n - 1) + 8);
  for (std::uint64_t s = 1; s < (1u << 20); s = s * 3 + 1) CHECK(costClassOf(s) <= costClassOf(s + 1));
}

TEST_CASE("a thief takes the most urgent top of the other heaps, never its own", "[engine][scheduler]") {
  ReadyHeaps heaps(3);
  heaps.push(0, {1, 2, 9});  // finer level
  heaps.push(1, {2, 1, 3});  // coarser, cheap
  heaps.push(1, {3, 1, 8});  // coarser, costly: the most urgent
  heaps.push(2, {4, 0, 0});  // the thief's own, coarsest
  auto stolen = heaps.steal(2);
  REQUIRE(stolen);
  CHECK(stolen->tile == 3);
  CHECK(heaps.steal(2)->tile == 2);
  CHECK(heaps.steal(2)->tile == 1);
  CHECK_FALSE(heaps.steal(2));
  CHECK(heaps.popOwn(2)->tile == 4);
}

TEST_CASE("threads popping and stealing at once take every item exactly once", "[engine][scheduler]") {
  constexpr int kThreads = 4, kItems = 20000;
  ReadyHeaps heaps(kThreads);
  for (int t = 0; t < kItems; ++t) heaps.push(t % kThreads, {t, t % 5, t % 7});
  std::vector<std::vector<int>> taken(kThreads);
  std::atomic<int> pushed{0};
  std::vector<std::thread> threads;
  for (int self = 0; self < kThreads; ++self)
    threads.emplace_back([&, self] {
      // Thread 0 only steals (its own heap is emptied by the others' steals); every thread pushes
      // new work while it goes, as a finished tile-level pushes the tile's next level.
      for (;;) {
        auto item = self == 0 ? heaps.steal(self) : heaps.popOwn(self);
        if (!item) item = heaps.steal(self);
        if (!item) {
          if (pushed.load() >= kItems / 2 && !heaps.anyReady()) return;
          continue;
        }
        taken[std::size_t(self)].push_back(item->tile);
        if (item->tile < kItems / 2) {
          heaps.push(self, {kItems + item->tile, item->level + 1, 0});
          pushed.fetch_add(1);
        }
      }
    });
  for (auto& t : threads) t.join();
  std::multiset<int> all;
  for (const auto& v : taken) all.insert(v.begin(), v.end());
  CHECK(all.size() == std::size_t(kItems + kItems / 2));
  CHECK(std::set<int>(all.begin(), all.end()).size() == all.size());
}
