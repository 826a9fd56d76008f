#include "schedule/schedulers.hpp"

#include <algorithm>
#include <deque>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/flow_graph.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "schedule/ready_heaps.hpp"

namespace tilecast::detail {

void runLevels(std::span<const int> tileLevels, int levels, const TileLevelTask& task,
               tbb::task_group_context& context) {
  std::vector<int> tiles;  // those that have this level
  for (int level = 0; level < levels; ++level) {
    tiles.clear();
    for (std::size_t t = 0; t < tileLevels.size(); ++t)
      if (level < tileLevels[t]) tiles.push_back(int(t));
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, tiles.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i < r.end(); ++i) task(tiles[i], level);
        },
        tbb::simple_partitioner(), context);
    if (context.is_group_execution_cancelled()) return;
  }
}

void runFlowGraph(std::span<const int> tileLevels, int levels, int threads, const TileLevelTask& task,
                  tbb::task_group_context& context) {
  // One node per level, without node priorities: a prioritised node's bodies go through one
  // graph-wide priority queue that every thread takes from, and those takes are serialised (the
  // simulator put that at 54–82 % of linear on 63 processors). Instead each thread keeps its own
  // heap of ready tile-levels (ReadyHeaps: coarsest level first, then the most expensive) and
  // runs a chain: render, put the tile's next level into its own heap, put its best item into that
  // level's node, which spawns the body into the thread's own task deque. An idle thread steals
  // the most urgent item of another heap. At most `threads` chains run; one ends when no heap has
  // work, and a thread that makes new work while fewer chains run starts another, which an idle
  // worker steals from its deque.
  using Node = tbb::flow::function_node<int, tbb::flow::continue_msg>;
  const int slots = std::max(threads, 1);
  ReadyHeaps ready(slots);
  // Dealt round-robin, so every heap holds some of the image's expensive tiles.
  for (std::size_t t = 0; t < tileLevels.size(); ++t) ready.push(int(t % std::size_t(slots)), {int(t), 0, 0});
  std::atomic<int> chains{0};
  // The graph outlives its nodes: a node's destructor removes it from its graph.
  tbb::flow::graph graph(context);
  std::vector<std::unique_ptr<Node>> nodes;

  auto slotOf = [slots] { return std::clamp(tbb::this_task_arena::current_thread_index(), 0, slots - 1); };
  auto tryStartChain = [&] {
    for (int n = chains.load(); n < slots;)
      if (chains.compare_exchange_weak(n, n + 1)) return true;
    return false;
  };
  // Continues the calling thread's chain with the best item it can find, or ends the chain.
  auto next = [&](int slot) {
    for (;;) {
      std::optional<ReadyItem> item = ready.popOwn(slot);
      if (!item) item = ready.steal(slot);
      if (item) {
        nodes[std::size_t(item->level)]->try_put(item->tile);
        return;
      }
      chains.fetch_sub(1);
      // A thread that pushed work just before the decrement saw all chains running and started
      // none; look once more so that work is not left to a single thread.
      if (!ready.anyReady() || !tryStartChain()) return;
    }
  };
  for (int level = 0; level < levels; ++level) {
    nodes.push_back(std::make_unique<Node>(graph, tbb::flow::unlimited, [&, level](int tile) {
      const int slot = slotOf();
      const std::optional<std::uint64_t> samples = task(tile, level);
      if (!samples) {  // cancelled: the chain ends here
        chains.fetch_sub(1);
        return tbb::flow::continue_msg();
      }
      if (level + 1 < tileLevels[std::size_t(tile)]) {
        ready.push(slot, {tile, level + 1, costClassOf(*samples)});
        if (tryStartChain()) next(slot);
      }
      next(slot);
      return tbb::flow::continue_msg();
    }));
  }
  for (int c = 0; c < slots && tryStartChain(); ++c) {
    if (std::optional<ReadyItem> item = ready.popOwn(c)) {
      nodes[0]->try_put(item->tile);
    } else {
      chains.fetch_sub(1);
      break;
    }
  }
  graph.wait_for_all();
}

namespace {

struct Item {
  int tile, level;
};

struct TileQueue {
  std::mutex mutex;
  std::deque<Item> items;
};

}  // namespace

void runQueues(std::span<const int> tileLevels, int threads, const TileLevelTask& task,
               const std::atomic<bool>& cancelled) {
  const int tiles = int(tileLevels.size());
  threads = std::max(1, std::min(threads, std::max(tiles, 1)));
  std::vector<TileQueue> queues(static_cast<std::size_t>(threads));
  // Dealt round-robin, so neighbouring (similarly expensive) tiles go to different threads.
  for (int t = 0; t < tiles; ++t) queues[std::size_t(t % threads)].items.push_back({t, 0});
  std::atomic<std::int64_t> remaining{std::accumulate(tileLevels.begin(), tileLevels.end(), std::int64_t(0))};

  auto steal = [&](int self) {
    // Take 1/N of the fullest queue, from its front: the tiles its owner would render next.
    int victim = -1;
    std::size_t most = 0;
    for (int q = 0; q < threads; ++q) {
      if (q == self) continue;
      std::lock_guard lock(queues[std::size_t(q)].mutex);
      if (queues[std::size_t(q)].items.size() > most) {
        most = queues[std::size_t(q)].items.size();
        victim = q;
      }
    }
    if (victim < 0) return false;
    std::deque<Item> taken;
    {
      std::lock_guard lock(queues[std::size_t(victim)].mutex);
      auto& from = queues[std::size_t(victim)].items;
      std::size_t n = (from.size() + std::size_t(threads) - 1) / std::size_t(threads);
      for (std::size_t i = 0; i < n && !from.empty(); ++i) {
        taken.push_back(from.front());
        from.pop_front();
      }
    }
    if (taken.empty()) return false;
    std::lock_guard lock(queues[std::size_t(self)].mutex);
    for (const Item& it : taken) queues[std::size_t(self)].items.push_back(it);
    return true;
  };

  tbb::parallel_for(0, threads, [&](int self) {
    TileQueue& own = queues[std::size_t(self)];
    while (remaining.load(std::memory_order_acquire) > 0 && !cancelled.load(std::memory_order_relaxed)) {
      Item it{};
      bool got = false;
      {
        std::lock_guard lock(own.mutex);
        if (!own.items.empty()) {
          it = own.items.front();
          own.items.pop_front();
          got = true;
        }
      }
      if (!got) {
        // Idle: steal, or wait for tiles still in flight on other threads to come back.
        if (!steal(self)) std::this_thread::yield();
        continue;
      }
      if (!task(it.tile, it.level)) return;  // cancelled
      remaining.fetch_sub(1, std::memory_order_acq_rel);
      if (it.level + 1 < tileLevels[std::size_t(it.tile)]) {
        // One level of the front tile, then to the back of the queue: round-robin over levels.
        std::lock_guard lock(own.mutex);
        own.items.push_back({it.tile, it.level + 1});
      }
    }
  });
}

}  // namespace tilecast::detail
