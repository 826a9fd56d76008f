/// @file
/// The progressive render engine: asynchronous frames of tile-levels, delivered as they finish.
#pragma once

#include <memory>

#include "tilecast/frame.hpp"
#include "tilecast/scene.hpp"
#include "tilecast/tile_sink.hpp"

namespace tilecast {

class FrameState;
class EngineCore;

/// A frame in flight: a future that can be polled, waited on and cancelled. Copyable; all copies
/// refer to the same frame. Thread-safe. A default-constructed handle is done and empty.
class RenderHandle {
 public:
  RenderHandle() = default;
  std::uint64_t epoch() const;
  double progress() const;  ///< fraction of the image's pixels delivered, 0..1
  bool done() const;
  void wait() const;
  bool waitForMs(double timeoutMs) const;  ///< true if done
  /// Stops the frame: no tile-level starts after this returns and the sink hears nothing more.
  /// Returns at once; wait() returns when the workers have let go of the frame.
  void cancel() const;
  FrameStats stats() const;  ///< final once done(); before, the epoch and pixels so far

 private:
  friend class EngineCore;
  explicit RenderHandle(std::shared_ptr<FrameState> state) : m_state(std::move(state)) {}
  std::shared_ptr<FrameState> m_state;
};

/// How an Engine runs its frames.
struct EngineOptions {
  int threads = 0;  ///< arena concurrency; 0: all hardware threads
};

/// Renders frames of one scene, one frame at a time: a new request cancels the frame in flight.
/// Frames run on the engine's own oneTBB arena (see engine_tbb.hpp to pass a service's arena).
/// Construction also builds every field's empty-space-skipping data for the default settings, so
/// the first frame does not wait for it. Thread-safe. The destructor cancels and waits for the
/// frame in flight.
class Engine {
 public:
  /// Throws std::invalid_argument for an invalid scene (see Scene::validate) or thread count.
  explicit Engine(Scene scene, EngineOptions options = {});
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Starts a frame and returns at once. Throws std::invalid_argument for a bad request (see
  /// validateRequest), or one whose scene holds a field that is not the engine's (same name, same
  /// volume). The sink is kept alive until the frame is done, and let go of before wait() returns.
  RenderHandle render(const FrameRequest& request, std::shared_ptr<TileSink> sink);
  /// Cancels the frame in flight, if any.
  void cancel();
  int concurrency() const;
  /// The scene the engine was made for: its fields' volumes are the only ones it renders.
  const Scene& scene() const;

 private:
  friend class EngineCore;
  explicit Engine(std::unique_ptr<EngineCore> core);
  std::unique_ptr<EngineCore> m_core;
};

}  // namespace tilecast
