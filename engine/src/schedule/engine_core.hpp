// The engine's implementation: a runner thread that takes the newest request and renders it in
// the arena, cancelling whatever it supersedes.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include <tbb/task_arena.h>

#include "schedule/frame_state.hpp"
#include "schedule/owned_arena.hpp"

namespace tilecast {

class EngineCore {
 public:
  // `external` (may be null) is a service's arena, which must outlive the engine.
  EngineCore(Scene scene, int threads, tbb::task_arena* external);
  ~EngineCore();

  // Engine's constructor from a core is private to the engine's implementation.
  static std::unique_ptr<Engine> wrap(std::unique_ptr<EngineCore> core) {
    return std::unique_ptr<Engine>(new Engine(std::move(core)));
  }
  RenderHandle submit(const FrameRequest& request, std::shared_ptr<TileSink> sink);
  void cancel();
  int concurrency() const { return m_arena->max_concurrency(); }
  const Scene& scene() const { return m_scene; }

 private:
  void runLoop();
  // Throws std::invalid_argument unless every field of `scene` is one of the engine's.
  void checkFields(const Scene& scene) const;

  const Scene m_scene;
  std::unique_ptr<detail::OwnedArena> m_ownArena;
  tbb::task_arena* m_arena = nullptr;

  std::mutex m_mutex;
  std::condition_variable m_cv;
  std::shared_ptr<FrameState> m_pending, m_current;
  bool m_stop = false;
  std::thread m_runner;
};

}  // namespace tilecast
