// The public face of the engine: Engine and RenderHandle over EngineCore and FrameState.
#include "tilecast/engine.hpp"

#include "schedule/engine_core.hpp"

namespace tilecast {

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

Engine::Engine(Scene scene, EngineOptions options)
    : m_core(std::make_unique<EngineCore>(std::move(scene), options.threads, nullptr)) {}

Engine::Engine(std::unique_ptr<EngineCore> core) : m_core(std::move(core)) {}

Engine::~Engine() = default;

RenderHandle Engine::render(const FrameRequest& request, std::shared_ptr<TileSink> sink) {
  return m_core->submit(request, std::move(sink));
}

void Engine::cancel() { m_core->cancel(); }
int Engine::concurrency() const { return m_core->concurrency(); }
const Scene& Engine::scene() const { return m_core->scene(); }

}  // namespace tilecast
