// The progressive render engine: asynchronous frames of tile-levels, delivered as they finish.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "tilecast/camera.hpp"
#include "tilecast/image.hpp"
#include "tilecast/refinement.hpp"
#include "tilecast/renderer.hpp"
#include "tilecast/transfer_function.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

enum class Scheduler {
  FlowGraph,  // levels are oneTBB flow-graph nodes, coarser ones at higher priority; work stealing
  Queues,     // Hancock & Hubbold: per-thread tile queues, round-robin over levels, steal 1/N
  Levels,     // a parallel_for over all tiles per level, with a barrier between levels
};

// "flowgraph", "queues", "levels"; parseScheduler throws std::invalid_argument for other names.
const char* toString(Scheduler scheduler);
Scheduler parseScheduler(std::string_view name);

enum class VoxelLayout {
  Linear,   // x fastest, then y, then z
  Blocked,  // small cubic blocks addressed through per-axis tables (Tx[x] + Ty[y] + Tz[z])
};

// One frame to render. The volume is the engine's; everything else may change every frame.
struct FrameRequest {
  std::uint64_t epoch = 0;  // the caller's frame id, echoed in every tile-level
  Camera camera;
  TransferFunction transferFunction;
  RenderSettings settings;  // settings.threads and settings.tileSize are ignored here
  ImageSize size;
  Refinement refinement{5, 16};  // 16-pixel tiles in 5 levels: the best measured (docs/BENCHMARKS.md)
  Scheduler scheduler = Scheduler::FlowGraph;
  VoxelLayout layout = VoxelLayout::Linear;
  int blockSize = 8;        // blocked layout: edge of a block in voxels (2..32)
  bool recordTrace = false; // keep a TaskRecord per tile-level in FrameStats::trace
  // Deliver each tile whose rays all miss the volume (in composite mode with empty-space skipping:
  // all of its visible cells) as one fill instead of its levels. Exact: the image is the same bit
  // for bit either way; off only to compare against.
  bool emptyTiles = true;
};

// Throws std::invalid_argument naming what is wrong if the request cannot be rendered.
void validateRequest(const FrameRequest& request);

// A finished tile-level, handed to the sink. The spans are valid only during the call.
//
// A fill is an empty tile's only delivery (every ray of the tile misses the volume, or crosses
// only cells the transfer function makes transparent): level 0, pixelCount 1, one pixel in `rgba`
// and `value` that every pixel of the tile, width × height, equals at every level. No other level
// of that tile follows: the tile is complete.
struct TileLevel {
  std::uint64_t epoch = 0;
  int tileX = 0, tileY = 0;          // tile index
  int x0 = 0, y0 = 0;                // pixel position of the tile's top-left corner
  int width = 0, height = 0;         // the tile's extent in the image (smaller at the edges)
  int level = 0;
  Refinement refinement;
  // The level's new pixels, in row-major order over the level's lattice within the tile
  // (Refinement::isNew): 4 floats RGBA each in `rgba`, one float each in `value`.
  std::span<const float> rgba;
  std::span<const float> value;
  int pixelCount = 0;
  bool fill = false;                 // the whole tile, at every level, is the one pixel given
  double startMs = 0, endMs = 0;     // since the frame started
  int thread = 0;                    // arena slot of the worker that rendered it
  std::uint64_t samples = 0;
};

// Receives tile-levels from worker threads, concurrently, as soon as each is done: implementations
// must be thread-safe and quick (hand the work on; never block on a network). A tile's level k+1
// is always delivered after its level k returned; a tile is delivered either level by level or as
// one fill (TileLevel::fill). No call starts after the frame's cancel() returns.
class TileSink {
 public:
  virtual ~TileSink() = default;
  virtual void deliver(const TileLevel& tileLevel) = 0;
};

// One task of a frame, for traces and the scheduling simulator.
struct TaskRecord {
  int tileX = 0, tileY = 0, level = 0;
  int thread = 0;
  double startMs = 0, endMs = 0;  // since the frame started
  std::uint64_t samples = 0;
  int pixels = 0;                 // of the image this task completed (a fill: its whole tile)
  std::uint64_t sequence = 0;     // delivery order within the frame
  bool fill = false;              // an empty tile's fill, the tile's only task
};

struct FrameStats {
  std::uint64_t epoch = 0;
  bool cancelled = false;
  double totalMs = 0;     // request to last tile-level delivered
  double level0Ms = 0;    // until every tile had its level 0
  // Of which the frame's set-up: the transfer-function table (and pre-integration), the
  // classification of the macrocells for it and the search for empty tiles, all redone every
  // frame (with no Engine built first, a volume's first frame also builds its macrocells).
  double setupMs = 0;
  std::uint64_t rays = 0, samples = 0;
  int tileLevels = 0;     // delivered (a fill counts once)
  int emptyTiles = 0;     // delivered as a fill: their finer levels were never scheduled
  std::int64_t pixels = 0;  // of the image delivered, a fill counting its whole tile
  int threads = 0;
  std::vector<TaskRecord> trace;  // if requested, in delivery order
};

namespace detail {
struct FrameState;
class EngineCore;
}  // namespace detail

// A frame in flight: a future that can be polled, waited on and cancelled. Copyable; all copies
// refer to the same frame. Thread-safe.
class RenderHandle {
 public:
  RenderHandle() = default;
  std::uint64_t epoch() const;
  double progress() const;  // fraction of the image's pixels delivered, 0..1
  bool done() const;
  void wait() const;
  bool waitForMs(double timeoutMs) const;  // true if done
  // Stops the frame: no tile-level starts after this returns and the sink hears nothing more.
  // Returns at once; wait() returns when the workers have let go of the frame.
  void cancel() const;
  FrameStats stats() const;  // final once done()

 private:
  friend class detail::EngineCore;
  explicit RenderHandle(std::shared_ptr<detail::FrameState> state) : m_state(std::move(state)) {}
  std::shared_ptr<detail::FrameState> m_state;
};

struct EngineOptions {
  int threads = 0;  // arena concurrency; 0: all hardware threads
};

// Renders frames of one volume, one frame at a time: a new request cancels the frame in flight.
// Frames run on the engine's own oneTBB arena (see engine_tbb.hpp to pass a service's arena).
// Construction also builds the volume's empty-space-skipping data for the default settings, so
// the first frame does not wait for it. Thread-safe. The destructor cancels and waits for the
// frame in flight.
class Engine {
 public:
  explicit Engine(std::shared_ptr<const Volume> volume, EngineOptions options = {});
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // Starts a frame and returns at once. Throws std::invalid_argument for a bad request.
  // The sink is kept alive until the frame is done.
  RenderHandle render(const FrameRequest& request, std::shared_ptr<TileSink> sink);
  // Cancels the frame in flight, if any.
  void cancel();
  int concurrency() const;
  const Volume& volume() const;

 private:
  friend class detail::EngineCore;
  explicit Engine(std::unique_ptr<detail::EngineCore> core);
  std::unique_ptr<detail::EngineCore> m_core;
};

// A sink that assembles tile-levels into an image, for offline rendering and tests.
// Missing pixels are filled by pixel replication: each copies the nearest rendered coarser pixel
// (the top-left lattice point of its cell at the tile's best level), as a viewer shows it.
// A fill sets its whole tile and makes it complete (bestLevel is then the last level).
class ImageAssembler : public TileSink {
 public:
  ImageAssembler(ImageSize size, Refinement refinement, Vec3 background = {0, 0, 0});
  void deliver(const TileLevel& tileLevel) override;
  // Snapshot with pixel replication. Call when no delivery is running (e.g. after wait()).
  Image image() const;
  int bestLevel(int tileX, int tileY) const;  // −1 before level 0 arrived
  std::int64_t pixelsReceived() const;        // a fill counts its whole tile

 private:
  struct State;
  std::shared_ptr<State> m_state;
};

}  // namespace tilecast
