// A frame in flight: its request, its sink, its cancellation, its progress and its statistics.
// Shared by the engine's runner, the workers rendering the frame and every RenderHandle.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <shared_mutex>

#include <tbb/task_group.h>

#include "tilecast/engine.hpp"

namespace tilecast {

class FrameState {
 public:
  using Clock = std::chrono::steady_clock;

  // `request` has been validated and its settings resolved (resolveRequest).
  FrameState(FrameRequest request, std::shared_ptr<TileSink> sink);

  const FrameRequest request;
  const Clock::time_point start = Clock::now();  // when the request arrived: response time starts here
  double msSinceStart() const { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

  // Cancellation. Deliveries hold `deliveryMutex` shared (through deliver()); cancel() takes it
  // exclusively, so once it returns no delivery is running and none will start.
  std::atomic<bool> cancelled{false};
  tbb::task_group_context context;
  void cancel();
  // Hands a tile-level to the sink unless the frame was cancelled (then returns false). `record`
  // runs under the same lock, just before the sink sees the tile-level.
  template <class Record> bool deliver(TileLevel& tileLevel, Record&& record);

  std::atomic<std::int64_t> pixelsDelivered{0};
  const std::int64_t totalPixels;
  std::atomic<std::uint64_t> sequence{0};

  // Completion: `stats` is written by the frame's runner before `finished` is set. finish() also
  // lets go of the sink (no delivery runs by then), so that a sink holding its own frame's
  // RenderHandle does not keep itself and the frame alive for ever.
  std::mutex doneMutex;
  std::condition_variable doneCv;
  bool finished = false;
  FrameStats stats;
  void finish(FrameStats final);

 private:
  std::shared_ptr<TileSink> m_sink;
  std::shared_mutex m_deliveryMutex;
  // Set while this thread is inside a sink's deliver(), so that a sink may cancel its own frame
  // without deadlocking on the delivery lock it already holds.
  static thread_local const FrameState* t_delivering;
};

template <class Record> bool FrameState::deliver(TileLevel& tileLevel, Record&& record) {
  std::shared_lock lock(m_deliveryMutex);
  if (cancelled.load(std::memory_order_relaxed)) return false;
  tileLevel.endMs = msSinceStart();
  record(tileLevel);
  struct Delivering {
    explicit Delivering(const FrameState* f) { t_delivering = f; }
    ~Delivering() { t_delivering = nullptr; }
  } delivering(this);
  m_sink->deliver(tileLevel);
  return true;
}

}  // namespace tilecast
