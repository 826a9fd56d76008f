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
class ProgressiveImage {
 public:
  ProgressiveImage() = default;
  /// An empty frame: no pixel known yet.
  ProgressiveImage(std::uint64_t epoch, int width, int height, Refinement refinement);

  std::uint64_t epoch() const { return m_epoch; }
  int width() const { return m_width; }
  int height() const { return m_height; }
  const Refinement& refinement() const { return m_refinement; }

  /// Applies one tile-level of this frame (RGBA8 records; RGBA32F ones are converted); a fill sets
  /// the whole tile and completes it. A snapshot record for level 0 (a fill too) first forgets
  /// whatever the tile had. Throws DecodeError if the record does not fit this frame (wrong tile,
  /// level out of order, wrong pixel count).
  void apply(const TileRecord& record, bool fromSnapshot = false);

  const TileGrid& tiles() const { return m_tiles; }
  /// −1 before level 0 arrived (and for a tile outside the frame).
  int bestLevel(int tileX, int tileY) const {
    return m_tiles.contains(tileX, tileY) ? m_best[std::size_t(m_tiles.indexOf(tileX, tileY))] : -1;
  }
  std::int64_t pixelsKnown() const { return m_known; }
  double fractionKnown() const { return m_width ? double(m_known) / (double(m_width) * m_height) : 0; }
  bool complete() const { return m_width > 0 && m_known == std::int64_t(m_width) * m_height; }

  /// RGBA8, row 0 at the top, missing pixels filled as asked (unknown tiles are zero).
  std::vector<std::uint8_t> rgba8(Fill fill = Fill::Replicate) const;
  /// Writes tile `tileIndex` as rgba8() shows it into `image`, a width() × height() RGBA8 buffer,
  /// so a viewer can refresh only the tiles a message touched. Precondition: 0 ≤ tileIndex < tiles().count().
  void tileRgba8(int tileIndex, Fill fill, std::uint8_t* image) const;

 private:
  std::uint64_t m_epoch = 0;
  int m_width = 0, m_height = 0;
  Refinement m_refinement;
  TileGrid m_tiles;
  std::vector<std::uint8_t> m_pixels;  ///< known pixels only
  std::vector<std::int8_t> m_best;     ///< per tile, −1: none
  std::int64_t m_known = 0;
};

}  // namespace tilecast::transport
