// Empty-space skipping: a coarse grid of cells, each with the range of the voxel values that any
// sample inside it can interpolate from, classified per frame against the transfer function.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "tf_table.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::detail {

class Macrocells {
 public:
  // Cells of cellSize³ voxels. A cell's range covers its voxels and a one-voxel apron, since a
  // trilinear sample in the cell reads up to one voxel beyond it. A cell holding a NaN never skips.
  Macrocells(const Volume& volume, int cellSize);

  int cellSize() const { return m_cellSize; }
  const std::int64_t* cells() const { return m_cells; }
  std::int64_t cellCount() const { return m_cells[0] * m_cells[1] * m_cells[2]; }
  float minOf(std::int64_t c) const { return m_min[std::size_t(c)]; }
  float maxOf(std::int64_t c) const { return m_max[std::size_t(c)]; }

 private:
  int m_cellSize;
  std::int64_t m_cells[3];
  std::vector<float> m_min, m_max;
};

// Per frame: which cells the transfer function makes fully transparent, read off the very table
// the composite loop uses, so a skipped sample is one that would have had opacity exactly 0.
class EmptyCells {
 public:
  EmptyCells() = default;
  EmptyCells(const Macrocells& cells, const TfTable& table);

  bool enabled() const { return !m_empty.empty(); }
  int cellSize() const { return m_cellSize; }
  // Cell index of a sample position in voxel coordinates (clamped into the grid).
  // A position that rounds into a neighbouring cell is still covered by that cell's apron.
  std::int64_t cellAt(float x, float y, float z) const {
    auto c = [&](float v, int a) {
      std::int64_t i = std::int64_t(std::fmax(v + 0.5f, 0.f) * m_invCellSize);
      return i < m_cells[a] ? i : m_cells[a] - 1;
    };
    return c(x, 0) + m_cells[0] * (c(y, 1) + m_cells[1] * c(z, 2));
  }
  bool empty(std::int64_t cell) const { return m_empty[std::size_t(cell)] != 0; }
  // The cell's box in voxel coordinates (cells partition the volume's cell box [-½, n-½]).
  void bounds(std::int64_t cell, float lo[3], float hi[3]) const {
    std::int64_t idx[3] = {cell % m_cells[0], (cell / m_cells[0]) % m_cells[1], cell / (m_cells[0] * m_cells[1])};
    for (int a = 0; a < 3; ++a) {
      lo[a] = float(idx[a] * m_cellSize) - 0.5f;
      hi[a] = float((idx[a] + 1) * m_cellSize) - 0.5f;
    }
  }
  double fractionEmpty() const;

 private:
  int m_cellSize = 8;
  float m_invCellSize = 1.f / 8;
  std::int64_t m_cells[3] = {0, 0, 0};
  std::vector<std::uint8_t> m_empty;
};

}  // namespace tilecast::detail
