#include "schedule/engine_core.hpp"

#include <stdexcept>

#include "schedule/frame_request.hpp"
#include "schedule/frame_runner.hpp"
#include "volume/volume_cache.hpp"

namespace tilecast {

EngineCore::EngineCore(Scene scene, int threads, tbb::task_arena* external) : m_scene(std::move(scene)) {
  m_scene.validate();
  if (threads < 0) throw std::invalid_argument("engine: thread count must not be negative");
  if (external) {
    m_arena = external;
  } else {
    // The runner thread joins the arena as its one external thread; the rest are TBB workers.
    m_ownArena = std::make_unique<detail::OwnedArena>(threads);
    m_arena = &m_ownArena->arena;
  }
  // The macrocells of the default cell size are built now rather than in the first frame, which
  // would otherwise pay for them (16 ms on the CT head): response time starts with that frame.
  m_arena->execute([&] {
    for (const Field& field : m_scene.fields()) VolumeCache::macrocells(*field.volume, RenderSettings{}.macrocellSize);
  });
  m_runner = std::thread([this] { runLoop(); });
}

EngineCore::~EngineCore() {
  {
    std::lock_guard lock(m_mutex);
    m_stop = true;
    if (m_pending) m_pending->cancel();
    if (m_current) m_current->cancel();
  }
  m_cv.notify_all();
  m_runner.join();
}

void EngineCore::checkFields(const Scene& scene) const {
  for (const Field& field : scene.fields()) {
    const Field* own = m_scene.find(field.name);
    if (!own) throw std::invalid_argument("engine: the request's field '" + field.name + "' is not one of the engine's");
    if (own->volume != field.volume)
      throw std::invalid_argument("engine: the request's field '" + field.name + "' holds another volume than the engine's");
  }
}

RenderHandle EngineCore::submit(const FrameRequest& request, std::shared_ptr<TileSink> sink) {
  if (!sink) throw std::invalid_argument("engine: the sink is null");
  FrameRequest resolved = detail::resolveRequest(request);
  checkFields(resolved.scene);
  auto frame = std::make_shared<FrameState>(std::move(resolved), std::move(sink));
  std::shared_ptr<FrameState> superseded;
  {
    std::lock_guard lock(m_mutex);
    // Newest wins: a request that never started is dropped, the frame in flight is cancelled.
    superseded = std::move(m_pending);
    if (m_current) m_current->cancel();
    m_pending = frame;
  }
  if (superseded) {
    superseded->cancel();
    FrameStats s;
    s.epoch = superseded->request.epoch;
    s.cancelled = true;
    superseded->finish(std::move(s));
  }
  m_cv.notify_all();
  return RenderHandle(frame);
}

void EngineCore::cancel() {
  std::lock_guard lock(m_mutex);
  if (m_pending) m_pending->cancel();
  if (m_current) m_current->cancel();
}

void EngineCore::runLoop() {
  for (;;) {
    std::shared_ptr<FrameState> frame;
    {
      std::unique_lock lock(m_mutex);
      m_cv.wait(lock, [&] { return m_stop || m_pending; });
      if (!m_pending) return;  // stopping with nothing left
      frame = std::move(m_pending);
      m_current = frame;
    }
    FrameStats stats;
    try {
      stats = detail::runFrame(*frame, *m_arena);
    } catch (...) {
      // The request was checked at submit, so this is a fault (out of memory, a sink that threw):
      // end the frame as cancelled rather than letting the runner thread die.
      stats.epoch = frame->request.epoch;
      stats.cancelled = true;
    }
    {
      std::lock_guard lock(m_mutex);
      m_current.reset();
    }
    frame->finish(std::move(stats));
  }
}

}  // namespace tilecast
