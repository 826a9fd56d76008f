#include "tilecast/engine.hpp"

#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "engine_core.hpp"
#include "volume_cache.hpp"
#include "frame.hpp"
#include "tilecast/engine_tbb.hpp"

namespace tilecast {

namespace detail {

EngineCore::EngineCore(std::shared_ptr<const Volume> volume, int threads, tbb::task_arena* external)
    : m_volume(std::move(volume)) {
  if (!m_volume || m_volume->empty()) throw std::invalid_argument("engine: the volume is empty");
  if (threads < 0) throw std::invalid_argument("engine: thread count must not be negative");
  if (external) {
    m_arena = external;
  } else {
    // The runner thread joins the arena as its one external thread; the rest are TBB workers.
    m_ownArena = std::make_unique<OwnedArena>(threads);
    m_arena = &m_ownArena->arena;
  }
  // The macrocells of the default cell size are built now rather than in the first frame, which
  // would otherwise pay for them (16 ms on the CT head): response time starts with that frame.
  m_arena->execute([&] { m_volume->cache().macrocells(*m_volume, RenderSettings{}.macrocellSize); });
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

RenderHandle EngineCore::submit(const FrameRequest& request, std::shared_ptr<TileSink> sink) {
  if (!sink) throw std::invalid_argument("engine: the sink is null");
  detail::validateRequest(request);
  auto frame = std::make_shared<FrameState>(request, std::move(sink));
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
      stats = runFrame(*frame, *m_volume, *m_arena);
    } catch (...) {
      // validateRequest() ran at submit, so this is a fault (e.g. out of memory): end the frame
      // as cancelled rather than letting the runner thread die.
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

int EngineCore::concurrency() const { return m_arena->max_concurrency(); }

}  // namespace detail

const char* toString(Scheduler scheduler) {
  switch (scheduler) {
    case Scheduler::FlowGraph: return "flowgraph";
    case Scheduler::Queues: return "queues";
    case Scheduler::Levels: return "levels";
  }
  return "?";
}

Scheduler parseScheduler(std::string_view name) {
  for (Scheduler s : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels})
    if (name == toString(s)) return s;
  throw std::invalid_argument("unknown scheduler '" + std::string(name) + "' (known: flowgraph, queues, levels)");
}

std::uint64_t RenderHandle::epoch() const { return m_state ? m_state->request.epoch : 0; }

double RenderHandle::progress() const {
  if (!m_state || m_state->totalPixels == 0) return 0;
  return double(m_state->pixelsDelivered.load()) / double(m_state->totalPixels);
}

bool RenderHandle::done() const {
  if (!m_state) return true;
  std::lock_guard lock(m_state->doneMutex);
  return m_state->finished;
}

void RenderHandle::wait() const {
  if (!m_state) return;
  std::unique_lock lock(m_state->doneMutex);
  m_state->doneCv.wait(lock, [&] { return m_state->finished; });
}

bool RenderHandle::waitForMs(double timeoutMs) const {
  if (!m_state) return true;
  std::unique_lock lock(m_state->doneMutex);
  return m_state->doneCv.wait_for(lock, std::chrono::duration<double, std::milli>(timeoutMs),
                                  [&] { return m_state->finished; });
}

void RenderHandle::cancel() const {
  if (m_state) m_state->cancel();
}

FrameStats RenderHandle::stats() const {
  if (!m_state) return {};
  std::lock_guard lock(m_state->doneMutex);
  if (m_state->finished) return m_state->stats;
  FrameStats partial;
  partial.epoch = m_state->request.epoch;
  partial.pixels = m_state->pixelsDelivered.load();
  return partial;
}

Engine::Engine(std::shared_ptr<const Volume> volume, EngineOptions options)
    : m_core(std::make_unique<detail::EngineCore>(std::move(volume), options.threads, nullptr)) {}

Engine::Engine(std::unique_ptr<detail::EngineCore> core) : m_core(std::move(core)) {}

Engine::~Engine() = default;

RenderHandle Engine::render(const FrameRequest& request, std::shared_ptr<TileSink> sink) {
  return m_core->submit(request, std::move(sink));
}

void Engine::cancel() { m_core->cancel(); }
int Engine::concurrency() const { return m_core->concurrency(); }
const Volume& Engine::volume() const { return m_core->volume(); }

std::unique_ptr<Engine> makeEngine(std::shared_ptr<const Volume> volume, tbb::task_arena& arena) {
  return detail::EngineCore::wrap(std::make_unique<detail::EngineCore>(std::move(volume), 0, &arena));
}

}  // namespace tilecast
