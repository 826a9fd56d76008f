// A frame in flight: its request, its sink, its cancellation and its statistics.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <vector>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "tilecast/engine.hpp"

namespace tilecast::detail {

struct FrameState {
  using Clock = std::chrono::steady_clock;

  FrameState(FrameRequest req, std::shared_ptr<TileSink> s);

  FrameRequest request;
  std::shared_ptr<TileSink> sink;
  Clock::time_point start = Clock::now();  // when the request arrived: response time starts here
  double msSinceStart() const {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  }

  // Cancellation. Deliveries hold `deliveryMutex` shared; cancel() takes it exclusively, so once
  // it returns no delivery is running and none will start.
  std::atomic<bool> cancelled{false};
  std::shared_mutex deliveryMutex;
  tbb::task_group_context context;
  void cancel();

  std::atomic<std::int64_t> pixelsDelivered{0};
  std::int64_t totalPixels = 0;
  std::atomic<std::uint64_t> sequence{0};

  // Completion.
  std::mutex doneMutex;
  std::condition_variable doneCv;
  bool finished = false;
  FrameStats stats;  // written by the frame's runner before `finished` is set
  void finish(FrameStats final);
};

// Renders the whole frame inside `arena` and returns when it is done or cancelled, filling the
// frame's stats (but not marking it finished). Throws nothing for a cancelled frame.
// Derived data (macrocells, blocked copies) comes from the volume's own cache.
FrameStats runFrame(FrameState& frame, const Volume& volume, tbb::task_arena& arena);

// Throws std::invalid_argument for a request that cannot be rendered.
void validateRequest(const FrameRequest& request);

}  // namespace tilecast::detail
