/// @file
/// A sink that assembles a frame's tile-levels into an image, for offline rendering and tests.
#pragma once

#include <cstdint>
#include <memory>

#include "tilecast/geometry.hpp"
#include "tilecast/image.hpp"
#include "tilecast/refinement.hpp"
#include "tilecast/tile_sink.hpp"

namespace tilecast {

/// Missing pixels are filled by pixel replication (forEachReplicatedPixel): each copies the
/// nearest rendered coarser pixel, as a viewer shows it. A fill sets its whole tile and makes it
/// complete (bestLevel is then the last level). deliver() is thread-safe for the disjoint tiles of
/// one frame; it throws std::invalid_argument for a tile-level that does not fit the image.
class ImageAssembler : public TileSink {
 public:
  /// Throws std::invalid_argument for a non-positive size or an inconsistent refinement.
  ImageAssembler(ImageSize size, Refinement refinement, Vec3 background = {0, 0, 0});
  void deliver(const TileLevel& tileLevel) override;
  /// Snapshot with pixel replication. Call when no delivery is running (e.g. after wait()).
  Image image() const;
  int bestLevel(int tileX, int tileY) const;  ///< −1 before level 0 arrived
  std::int64_t pixelsReceived() const;        ///< a fill counts its whole tile

 private:
  struct State;
  std::shared_ptr<State> m_state;
};

}  // namespace tilecast
