#include "schedule/frame_state.hpp"

namespace tilecast {

thread_local const FrameState* FrameState::t_delivering = nullptr;

FrameState::FrameState(FrameRequest r, std::shared_ptr<TileSink> s)
    : request(std::move(r)),
      context(tbb::task_group_context::bound, tbb::task_group_context::default_traits),
      totalPixels(std::int64_t(request.size.width) * request.size.height), m_sink(std::move(s)) {}

void FrameState::cancel() {
  if (t_delivering == this) {
    cancelled.store(true);
  } else {
    std::unique_lock lock(m_deliveryMutex);
    cancelled.store(true);
  }
  context.cancel_group_execution();
}

void FrameState::finish(FrameStats final) {
  // Before `finished`: once wait() returns the engine holds the sink no more (engine.hpp). Outside
  // doneMutex, as the sink's destructor may be the user's code.
  m_sink.reset();
  {
    std::lock_guard lock(doneMutex);
    stats = std::move(final);
    finished = true;
  }
  doneCv.notify_all();
}

}  // namespace tilecast
