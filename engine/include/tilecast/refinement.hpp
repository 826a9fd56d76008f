/// @file
/// The refinement pattern and the tile lattice: square tiles rendered coarse-to-fine.
///
/// With L levels the refinement cell is C = 2^(L−1) pixels square. Level 0 renders the top-left
/// pixel of every cell; level k renders the pixels on the lattice of stride C / 2^k that no coarser
/// level rendered. An 8 × 8 cell in 4 levels renders 1, 3, 12 and 48 pixels:
///
///     0 3 2 3 1 3 2 3        (the digit is the level that renders the pixel)
///     3 3 3 3 3 3 3 3
///     2 3 2 3 2 3 2 3
///     3 3 3 3 3 3 3 3
///     1 3 2 3 1 3 2 3
///     ...
///
/// A tile, the unit of work and of delivery, is normally one cell (tileSize = C, the paper's
/// T = 2^(L−1)). It may hold several cells (tileSize a multiple of C); a one-level render uses
/// that to keep its tiles from shrinking to single pixels. Tiles at the right and bottom edges of
/// an image are partial: their lattice points outside the image are absent.
///
/// These rules are written once, here: the renderer, the image assembler, the viewer's model, the
/// publisher, the wire decoder and the empty-tile search all walk tiles and pixels through
/// TileGrid and forEachNewPixel, so the bit-identity guarantee and the wire format cannot drift
/// apart. All of it is plain value types and functions: thread-safe, no allocation.
#pragma once

#include <stdexcept>

namespace tilecast {

/// How a frame is refined: `levels` passes over tiles of `tileSize` pixels.
struct Refinement {
  int levels = 4;
  int tileSize = 8;

  /// L levels with tiles of one cell (tileSize 2^(L−1)); a single level gets 16-pixel tiles.
  /// Throws std::invalid_argument unless 1 ≤ levels ≤ 8.
  static Refinement fromLevels(int levels);
  /// Tiles of tileSize pixels, one cell each: levels = log2(tileSize) + 1. Throws
  /// std::invalid_argument unless tileSize is a power of two in 1..128.
  static Refinement fromTileSize(int tileSize);
  /// Throws std::invalid_argument if the pattern is inconsistent.
  void validate() const;

  int cellSize() const { return 1 << (levels - 1); }
  /// Distance between the pixels of `level` (and of every coarser level).
  int stride(int level) const { return cellSize() >> level; }
  /// True if the pixel at (x, y), relative to its tile, is first rendered at `level`.
  bool isNew(int x, int y, int level) const {
    int s = stride(level);
    if (x % s || y % s) return false;
    return level == 0 || (x % (2 * s)) || (y % (2 * s));
  }
  /// The level at which pixel (x, y) of a tile is first rendered.
  int levelOf(int x, int y) const;
  /// Pixels first rendered at `level` in a tile of w × h pixels (w, h ≤ tileSize).
  int newPixels(int w, int h, int level) const;

  bool operator==(const Refinement&) const = default;
};

/// One tile of an image: its index and the pixels it covers.
struct TileRect {
  int tileX = 0, tileY = 0;   ///< tile index
  int x0 = 0, y0 = 0;         ///< pixel position of the top-left corner
  int width = 0, height = 0;  ///< extent in the image: tileSize, less at the right and bottom edges
};

/// The tiles of a width × height image, row-major: tile t is (t % tilesX(), t / tilesX()).
class TileGrid {
 public:
  TileGrid() = default;
  /// Throws std::invalid_argument unless width, height and tileSize are positive.
  TileGrid(int width, int height, int tileSize);

  int width() const { return m_width; }
  int height() const { return m_height; }
  int tileSize() const { return m_tileSize; }
  int tilesX() const { return m_tilesX; }
  int tilesY() const { return m_tilesY; }
  int count() const { return m_tilesX * m_tilesY; }
  bool contains(int tileX, int tileY) const { return tileX >= 0 && tileY >= 0 && tileX < m_tilesX && tileY < m_tilesY; }
  int indexOf(int tileX, int tileY) const { return tileY * m_tilesX + tileX; }
  /// Precondition: contains(tileX, tileY), or 0 ≤ index < count().
  TileRect tile(int tileX, int tileY) const;
  TileRect tile(int index) const { return tile(index % m_tilesX, index / m_tilesX); }

 private:
  int m_width = 0, m_height = 0, m_tileSize = 1, m_tilesX = 0, m_tilesY = 0;
};

/// The rows of the pixels first rendered at `level` in a tile `height` pixels high, in the order a
/// tile-level carries them: row-major over the level's lattice. On rows that a coarser level
/// already visited only the odd lattice columns are new; on the others every lattice column is.
/// Calls row(y, xFirst, xStep) per row (coordinates relative to the tile); the row's pixels are
/// x = xFirst, xFirst + xStep, … below the tile's width. Stops early when row returns false;
/// returns whether it ran to the end.
template <class Row> bool forEachNewRow(const Refinement& r, int height, int level, Row&& row) {
  const int s = r.stride(level);
  for (int y = 0; y < height; y += s) {
    const bool coarseRow = level > 0 && y % (2 * s) == 0;
    if (!row(y, coarseRow ? s : 0, coarseRow ? 2 * s : s)) return false;
  }
  return true;
}

/// Calls pixel(x, y) for every pixel first rendered at `level`, in the order of forEachNewRow.
template <class Pixel> void forEachNewPixel(const Refinement& r, int width, int height, int level, Pixel&& pixel) {
  forEachNewRow(r, height, level, [&](int y, int xFirst, int xStep) {
    for (int x = xFirst; x < width; x += xStep) pixel(x, y);
    return true;
  });
}

/// In a tile whose best level so far is `level` (0 ≤ level < levels − 1), every pixel not yet
/// rendered, with the rendered pixel a viewer shows in its place: the top-left lattice point of
/// its cell at that level. Calls pixel(x, y, sourceX, sourceY), relative to the tile.
template <class Pixel> void forEachReplicatedPixel(const Refinement& r, int width, int height, int level, Pixel&& pixel) {
  const int s = r.stride(level);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int sx = x - x % s, sy = y - y % s;
      if (sx != x || sy != y) pixel(x, y, sx, sy);
    }
}

}  // namespace tilecast
