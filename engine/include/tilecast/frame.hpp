/// @file
/// A frame for the progressive engine: what to render (FrameRequest) and what it took
/// (FrameStats, TaskRecord).
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "tilecast/camera.hpp"
#include "tilecast/image.hpp"
#include "tilecast/refinement.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

/// How a frame's tile-levels are spread over the engine's threads.
enum class Scheduler {
  FlowGraph,  ///< levels are oneTBB flow-graph nodes, coarser ones at higher priority; work stealing
  Queues,     ///< Hancock & Hubbold: per-thread tile queues, round-robin over levels, steal 1/N
  Levels,     ///< a parallel_for over all tiles per level, with a barrier between levels
};

/// "flowgraph", "queues", "levels".
const char* toString(Scheduler scheduler);
/// The scheduler of a name; throws std::invalid_argument naming the known ones for any other.
Scheduler parseScheduler(std::string_view name);

/// How the voxels are stored while a frame renders.
enum class VoxelLayout {
  Linear,   ///< x fastest, then y, then z
  Blocked,  ///< small cubic blocks addressed through per-axis tables (Tx[x] + Ty[y] + Tz[z])
};

/// One frame to render. A value type; everything may change from one frame to the next.
struct FrameRequest {
  std::uint64_t epoch = 0;  ///< the caller's frame id, echoed in every tile-level
  /// The fields to draw and how each looks: the engine's scene or a part of it, with any
  /// transfer functions (Engine::render checks that every field is one of the engine's).
  Scene scene;
  Camera camera;
  RenderSettings settings;  ///< settings.threads and settings.tileSize are the one-shot render()'s
  ImageSize size;
  Refinement refinement{5, 16};  ///< 16-pixel tiles in 5 levels: the best measured (docs/BENCHMARKS.md)
  Scheduler scheduler = Scheduler::FlowGraph;
  VoxelLayout layout = VoxelLayout::Linear;
  int blockSize = 8;         ///< blocked layout: edge of a block in voxels (2..32)
  bool recordTrace = false;  ///< keep a TaskRecord per tile-level in FrameStats::trace
  /// Deliver each tile whose rays all miss the volume (in composite mode with empty-space
  /// skipping: all of its visible cells) as one fill instead of its levels. Exact: the image is the
  /// same bit for bit either way; off only to compare against.
  bool emptyTiles = true;
};

/// Throws std::invalid_argument naming what is wrong if the request cannot be rendered: its
/// scene (see Scene::validate), its settings (see resolveSettings), its refinement or block size.
void validateRequest(const FrameRequest& request);

/// One task of a frame, for traces and the scheduling simulator.
struct TaskRecord {
  int tileX = 0, tileY = 0, level = 0;
  int thread = 0;
  double startMs = 0, endMs = 0;  ///< since the frame started
  std::uint64_t samples = 0;
  int pixels = 0;              ///< of the image this task completed (a fill: its whole tile)
  std::uint64_t sequence = 0;  ///< delivery order within the frame
  bool fill = false;           ///< an empty tile's fill, the tile's only task
};

/// What a frame took. Final once the frame is done (RenderHandle::done()).
struct FrameStats {
  std::uint64_t epoch = 0;
  bool cancelled = false;
  double totalMs = 0;   ///< request to last tile-level delivered
  double level0Ms = 0;  ///< until every tile had its level 0
  /// Of which the frame's set-up: the transfer-function table (and pre-integration), the
  /// classification of the macrocells for it and the search for empty tiles, all redone every
  /// frame (with no Engine built first, a volume's first frame also builds its macrocells).
  double setupMs = 0;
  double stepMm = 0;           ///< the step the frame sampled with (chosen or given)
  double ertAlpha = 1;         ///< the early termination it used (composite)
  double predictedPsnrDb = 0;  ///< what the quality control predicted (0: the settings fixed both)
  std::uint64_t rays = 0, samples = 0;
  int tileLevels = 0;       ///< delivered (a fill counts once)
  int emptyTiles = 0;       ///< delivered as a fill: their finer levels were never scheduled
  std::int64_t pixels = 0;  ///< of the image delivered, a fill counting its whole tile
  int threads = 0;
  std::vector<TaskRecord> trace;  ///< if requested, in delivery order
};

}  // namespace tilecast
