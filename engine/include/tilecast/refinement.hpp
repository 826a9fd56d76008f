// The refinement pattern: square tiles rendered coarse-to-fine.
//
// With L levels the refinement cell is C = 2^(L−1) pixels square. Level 0 renders the top-left
// pixel of every cell; level k renders the pixels on the lattice of stride C / 2^k that no coarser
// level rendered. An 8 × 8 cell in 4 levels renders 1, 3, 12 and 48 pixels:
//
//     0 3 2 3 1 3 2 3        (the digit is the level that renders the pixel)
//     3 3 3 3 3 3 3 3
//     2 3 2 3 2 3 2 3
//     3 3 3 3 3 3 3 3
//     1 3 2 3 1 3 2 3
//     ...
//
// A tile, the unit of work and of delivery, is normally one cell (tileSize = C, the paper's
// T = 2^(L−1)). It may hold several cells (tileSize a multiple of C); a one-level render uses
// that to keep its tiles from shrinking to single pixels. Tiles at the right and bottom edges of
// an image are partial: their lattice points outside the image are absent.
#pragma once

#include <stdexcept>

namespace tilecast {

struct Refinement {
  int levels = 4;
  int tileSize = 8;

  // L levels with tiles of one cell (tileSize 2^(L−1)); a single level gets 16-pixel tiles.
  // Throws std::invalid_argument unless 1 ≤ levels ≤ 8.
  static Refinement fromLevels(int levels);
  // Tiles of tileSize pixels, one cell each: levels = log2(tileSize) + 1. Throws
  // std::invalid_argument unless tileSize is a power of two in 1..128.
  static Refinement fromTileSize(int tileSize);
  // Throws std::invalid_argument if the pattern is inconsistent.
  void validate() const;

  int cellSize() const { return 1 << (levels - 1); }
  // Distance between the pixels of `level` (and of every coarser level).
  int stride(int level) const { return cellSize() >> level; }
  // True if the pixel at (x, y), relative to its tile, is first rendered at `level`.
  bool isNew(int x, int y, int level) const {
    int s = stride(level);
    if (x % s || y % s) return false;
    return level == 0 || (x % (2 * s)) || (y % (2 * s));
  }
  // The level at which pixel (x, y) of a tile is first rendered.
  int levelOf(int x, int y) const;
  // Pixels first rendered at `level` in a tile of w × h pixels (w, h ≤ tileSize).
  int newPixels(int w, int h, int level) const;
};

}  // namespace tilecast
