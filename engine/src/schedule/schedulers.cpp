#include "schedule/schedulers.hpp"

#include <deque>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/flow_graph.h>
#include <tbb/parallel_for.h>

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
  // Each level is a FIFO buffer feeding a node of `threads` concurrent bodies that pulls from it
  // (rejecting policy). The buffers keep tiles in row-major order, so neighbouring tiles, which
  // read the same voxels, run close together in time; with a body limit of one per thread, only a
  // few tasks per level are ever spawned, so the graph's priority queue stays tiny and coarser
  // levels (higher node priority) still run first whenever they have work.
  using Buffer = tbb::flow::queue_node<int>;
  using Node = tbb::flow::multifunction_node<int, std::tuple<int>, tbb::flow::rejecting>;
  tbb::flow::graph graph(context);
  std::vector<std::unique_ptr<Buffer>> buffers;
  std::vector<std::unique_ptr<Node>> nodes;
  const std::size_t concurrency = std::size_t(std::max(threads, 1));
  for (int level = 0; level < levels; ++level) {
    auto priority = static_cast<tbb::flow::node_priority_t>(levels - level);
    buffers.push_back(std::make_unique<Buffer>(graph));
    nodes.push_back(std::make_unique<Node>(
        graph, concurrency,
        [&task, tileLevels, level](int tile, Node::output_ports_type& out) {
          if (task(tile, level) && level + 1 < tileLevels[std::size_t(tile)]) std::get<0>(out).try_put(tile);
        },
        priority));
    tbb::flow::make_edge(*buffers[level], *nodes[level]);
    if (level > 0) tbb::flow::make_edge(tbb::flow::output_port<0>(*nodes[level - 1]), *buffers[level]);
  }
  for (std::size_t t = 0; t < tileLevels.size(); ++t) buffers[0]->try_put(int(t));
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
