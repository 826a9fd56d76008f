// Empty-space skipping, the data: a coarse grid of cells, each with the range of the voxel values
// that any sample inside it can interpolate from. Built once per volume and cell size
// (VolumeCache); classified per frame (setup/empty_cells.hpp) and walked by rays
// (render/cell_walk.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast::detail {

// Cells of size³ voxels partitioning the volume's cell box: cell c along an axis spans voxel
// coordinates [c·size − ½, (c+1)·size − ½).
struct CellGrid {
  int size = 8;
  float invSize = 1.f / 8;
  std::int64_t n[3] = {0, 0, 0};

  std::int64_t count() const { return n[0] * n[1] * n[2]; }
  std::int64_t indexOf(float v, int a) const {
    const float shifted = v + 0.5f;
    const std::int64_t i = std::int64_t((shifted > 0.f ? shifted : 0.f) * invSize);  // NaN: cell 0
    return i < n[a] ? i : n[a] - 1;
  }
  // Cell of a position in voxel coordinates (clamped into the grid).
  std::int64_t cellAt(float x, float y, float z) const {
    return indexOf(x, 0) + n[0] * (indexOf(y, 1) + n[1] * indexOf(z, 2));
  }
  float lowerFace(std::int64_t i) const { return float(i * size) - 0.5f; }
};

class Macrocells {
 public:
  // A cell's range covers its voxels and a one-voxel apron, since a trilinear sample in the cell
  // reads up to one voxel beyond it; a sample up to half a voxel outside the cell is still
  // covered, which absorbs any rounding in deciding which cell a sample is in. A cell holding a
  // NaN has the range [−∞, +∞] and never skips. minOf and maxOf bound every trilinear sample in
  // the cell as the sampler computes it, float rounding included.
  Macrocells(const Volume& volume, int cellSize);

  const CellGrid& grid() const { return m_grid; }
  std::int64_t cellCount() const { return m_grid.count(); }
  float minOf(std::int64_t c) const { return m_min[std::size_t(c)]; }
  float maxOf(std::int64_t c) const { return m_max[std::size_t(c)]; }

 private:
  CellGrid m_grid;
  std::vector<float> m_min, m_max;
};

}  // namespace tilecast::detail
