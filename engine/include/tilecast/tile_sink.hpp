/// @file
/// Where a frame's finished tile-levels go: the TileSink interface and the TileLevel it receives.
#pragma once

#include <cstdint>
#include <span>

#include "tilecast/refinement.hpp"

namespace tilecast {

/// A finished tile-level, handed to the sink. The spans are valid only during the call.
///
/// A fill is an empty tile's only delivery (every ray of the tile misses the volume, or crosses
/// only cells the transfer function makes transparent): level 0, pixelCount 1, one pixel in `rgba`
/// and `value` that every pixel of the tile, width × height, equals at every level. No other level
/// of that tile follows: the tile is complete.
struct TileLevel {
  std::uint64_t epoch = 0;
  int tileX = 0, tileY = 0;   ///< tile index
  int x0 = 0, y0 = 0;         ///< pixel position of the tile's top-left corner
  int width = 0, height = 0;  ///< the tile's extent in the image (smaller at the edges)
  int level = 0;
  Refinement refinement;
  /// The level's new pixels, in the order of forEachNewPixel (refinement.hpp): 4 floats RGBA
  /// each in `rgba`, one float each in `value`.
  std::span<const float> rgba;
  std::span<const float> value;
  int pixelCount = 0;
  bool fill = false;              ///< the whole tile, at every level, is the one pixel given
  double startMs = 0, endMs = 0;  ///< since the frame started
  int thread = 0;                 ///< arena slot of the worker that rendered it
  std::uint64_t samples = 0;
};

/// Receives tile-levels from worker threads, concurrently, as soon as each is done: implementations
/// must be thread-safe and quick (hand the work on; never block on a network). A tile's level k+1
/// is always delivered after its level k returned; a tile is delivered either level by level or as
/// one fill (TileLevel::fill). No call starts after the frame's cancel() returns. An exception
/// from deliver() stops the frame: an Engine's frame ends as cancelled, render() rethrows it.
class TileSink {
 public:
  virtual ~TileSink();
  virtual void deliver(const TileLevel& tileLevel) = 0;
};

}  // namespace tilecast
