#include "tilecast/refinement.hpp"

#include <algorithm>
#include <string>

#include "core/check.hpp"

namespace tilecast {

Refinement Refinement::fromLevels(int levels) {
  if (levels < 1 || levels > 8)
    throw std::invalid_argument("refinement levels must be in 1..8, got " + std::to_string(levels));
  return {levels, levels == 1 ? 16 : 1 << (levels - 1)};
}

Refinement Refinement::fromTileSize(int tileSize) {
  if (tileSize < 1 || tileSize > 128 || (tileSize & (tileSize - 1)))
    throw std::invalid_argument("tile size must be a power of two in 1..128, got " + std::to_string(tileSize));
  int levels = 1;
  while ((1 << (levels - 1)) < tileSize) ++levels;
  return {levels, tileSize};
}

void Refinement::validate() const {
  if (levels < 1 || levels > 8)
    throw std::invalid_argument("refinement levels must be in 1..8, got " + std::to_string(levels));
  if (tileSize < 1 || tileSize > 256 || tileSize % cellSize() != 0)
    throw std::invalid_argument("tile size " + std::to_string(tileSize) + " must be a multiple of the cell size " +
                                std::to_string(cellSize()) + " and at most 256");
}

int Refinement::levelOf(int x, int y) const {
  for (int k = 0; k < levels; ++k)
    if (isNew(x, y, k)) return k;
  return levels - 1;
}

int Refinement::newPixels(int w, int h, int level) const {
  auto onLattice = [](int n, int s) { return (n + s - 1) / s; };
  int s = stride(level);
  int total = onLattice(w, s) * onLattice(h, s);
  if (level == 0) return total;
  return total - onLattice(w, 2 * s) * onLattice(h, 2 * s);
}

TileGrid::TileGrid(int width, int height, int tileSize)
    : m_width(width), m_height(height), m_tileSize(tileSize) {
  if (width <= 0 || height <= 0 || tileSize <= 0)
    throw std::invalid_argument("tile grid: width, height and tile size must be positive, got " + std::to_string(width) +
                                "x" + std::to_string(height) + " in tiles of " + std::to_string(tileSize));
  m_tilesX = (width + tileSize - 1) / tileSize;
  m_tilesY = (height + tileSize - 1) / tileSize;
}

TileRect TileGrid::tile(int tileX, int tileY) const {
  TILECAST_DCHECK(contains(tileX, tileY));
  const int x0 = tileX * m_tileSize, y0 = tileY * m_tileSize;
  return {tileX, tileY, x0, y0, std::min(m_tileSize, m_width - x0), std::min(m_tileSize, m_height - y0)};
}

}  // namespace tilecast
