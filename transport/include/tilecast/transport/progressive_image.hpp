/// @file
/// A viewer's picture of a frame while its tile-levels arrive: the model of a progressive image.
/// No GUI, no network: fed with decoded records, asked for pixels.
#pragma once

#include <cstdint>
#include <vector>

#include "tilecast/refinement.hpp"
#include "tilecast/transport/packet.hpp"

namespace tilecast::transport {

/// How a viewer shows the pixels of a tile that have not arrived yet.
enum class Fill {
  Replicate,  ///< a missing pixel copies the rendered pixel at the top-left of its cell
  Bilinear,   ///< a missing pixel blends the rendered lattice pixels around it
};

/// Not thread-safe: owned by one thread (a subscriber's network thread), copied out for display.
///
/// Trusts nothing it is given: a record that does not fit the frame is rejected whole. Memory is
/// taken as records arrive, one row of tiles at a time, never for a frame merely announced: an
/// 8192 × 8192 frame costs a few kilobytes until its pixels come (and at most 256 MiB when all
/// have); rgba8() makes the whole picture only when it is shown.
class ProgressiveImage {
 public:
  ProgressiveImage() = default;
  /// An empty frame: no pixel known yet. Throws std::invalid_argument for a refinement that is not
  /// valid or a size outside 1..kMaxImageSide.
  ProgressiveImage(std::uint64_t epoch, int width, int height, Refinement refinement);

  std::uint64_t epoch() const { return m_epoch; }
  int width() const { return m_width; }
  int height() const { return m_height; }
  const Refinement& refinement() const { return m_refinement; }

  /// Applies one tile-level of this frame (RGBA8 records; RGBA32F ones are converted); a fill sets
  /// the whole tile and completes it. A snapshot record for level 0 (a fill too) first forgets
  /// whatever the tile had. Throws DecodeError, changing nothing, if the record does not fit this
  /// frame: a tile outside it, a level beyond its levels or out of order, a pixel count or payload
  /// that is not the tile's.
  void apply(const TileRecord& record, bool fromSnapshot = false);

  const TileGrid& tiles() const { return m_tiles; }
  /// −1 before level 0 arrived (and for a tile outside the frame).
  int bestLevel(int tileX, int tileY) const;
  std::int64_t pixelsKnown() const { return m_known; }
  double fractionKnown() const { return m_width ? double(m_known) / (double(m_width) * m_height) : 0; }
  bool complete() const { return m_width > 0 && m_known == std::int64_t(m_width) * m_height; }
  /// Bytes held for pixels and bookkeeping, to show the bound above holds.
  std::size_t allocatedBytes() const;

  /// RGBA8, row 0 at the top, missing pixels filled as asked (unknown tiles are zero).
  std::vector<std::uint8_t> rgba8(Fill fill = Fill::Replicate) const;
  /// Writes tile `tileIndex` as rgba8() shows it into `image`, a width() × height() RGBA8 buffer,
  /// so a viewer can refresh only the tiles a message touched. Precondition: 0 ≤ tileIndex < tiles().count().
  void tileRgba8(int tileIndex, Fill fill, std::uint8_t* image) const;

 private:
  // One row of tiles: its known pixels (width × the row's height, RGBA8) and each tile's best
  // level (−1: none). Empty until the first record of the row arrives.
  struct Band {
    std::vector<std::uint8_t> pixels;
    std::vector<std::int8_t> best;
  };
  Band& band(int tileY);
  std::uint8_t* pixel(Band& b, const TileRect& tile, int x, int y) {
    return &b.pixels[(std::size_t(y) * std::size_t(m_width) + std::size_t(tile.x0 + x)) * 4];
  }

  std::uint64_t m_epoch = 0;
  int m_width = 0, m_height = 0;
  Refinement m_refinement;
  TileGrid m_tiles;
  std::vector<Band> m_bands;  // one per row of tiles
  std::int64_t m_known = 0;
};

}  // namespace tilecast::transport
