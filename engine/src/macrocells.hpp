// Empty-space skipping: a coarse grid of cells, each with the range of the voxel values that any
// sample inside it can interpolate from, classified per frame against the transfer function, and
// a 3D DDA that walks a ray through the cells.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "sampler.hpp"
#include "tf_table.hpp"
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

// Per frame: which cells the transfer function makes fully transparent, read off the very table
// the composite loop uses, so a skipped sample is one that would have had opacity exactly 0.
class EmptyCells {
 public:
  EmptyCells() = default;
  EmptyCells(const Macrocells& cells, const TfTable& table);

  bool enabled() const { return !m_empty.empty(); }
  const CellGrid& grid() const { return m_grid; }
  std::int64_t cellAt(float x, float y, float z) const { return m_grid.cellAt(x, y, z); }
  bool empty(std::int64_t cell) const { return m_empty[std::size_t(cell)] != 0; }
  // Whether the transfer function is transparent over both cells' ranges and everything between
  // them: then a pre-integrated segment from one cell to the other is transparent too.
  bool emptyTogether(std::int64_t a, std::int64_t b) const {
    const Entries &x = m_entries[std::size_t(a)], &y = m_entries[std::size_t(b)];
    return m_prefix[std::size_t(std::max(x.last, y.last)) + 1] == m_prefix[std::min(x.first, y.first)];
  }

 private:
  struct Entries {
    std::uint16_t first, last;  // the table entries a lookup in the cell can read
  };
  CellGrid m_grid;
  std::vector<std::uint8_t> m_empty;
  std::vector<Entries> m_entries;
  std::vector<std::uint32_t> m_prefix;  // TfTable::opaquePrefix()
};

// Amanatides & Woo's 3D DDA: the cells a ray o + t·d (voxel coordinates) crosses, in order, from
// parameter tStart on. Each face crossing is computed from the cell index, not accumulated, so
// long rays do not drift.
class CellWalk {
 public:
  CellWalk(const CellGrid& g, Vec3f o, Vec3f d, float tStart) : m_grid(&g) {
    const float oa[3] = {o.x, o.y, o.z}, da[3] = {d.x, d.y, d.z};
    for (int a = 0; a < 3; ++a) {
      m_o[a] = oa[a];
      m_idx[a] = g.indexOf(oa[a] + tStart * da[a], a);
      m_step[a] = da[a] > 0.f ? 1 : da[a] < 0.f ? -1 : 0;
      m_invD[a] = m_step[a] != 0 ? 1.f / da[a] : 0.f;
      m_tNext[a] = faceCrossing(a);
    }
  }
  std::int64_t cell() const { return m_idx[0] + m_grid->n[0] * (m_idx[1] + m_grid->n[1] * m_idx[2]); }
  // Where the ray leaves the current cell.
  TILECAST_HOT float tExit() const { return minOf(m_tNext[0], minOf(m_tNext[1], m_tNext[2])); }
  // Moves to the next cell; false once the ray has left the grid.
  TILECAST_HOT bool advance() {
    const int a = m_tNext[0] <= m_tNext[1] ? (m_tNext[0] <= m_tNext[2] ? 0 : 2) : (m_tNext[1] <= m_tNext[2] ? 1 : 2);
    if (m_step[a] == 0) return false;
    m_idx[a] += m_step[a];
    if (m_idx[a] < 0 || m_idx[a] >= m_grid->n[a]) return false;
    m_tNext[a] = faceCrossing(a);
    return true;
  }

 private:
  float faceCrossing(int a) const {
    if (m_step[a] == 0) return INFINITY;
    return (m_grid->lowerFace(m_idx[a] + (m_step[a] > 0)) - m_o[a]) * m_invD[a];
  }
  const CellGrid* m_grid;
  float m_o[3], m_invD[3], m_tNext[3];
  std::int64_t m_idx[3];
  int m_step[3];
};

// Splits the n points of a ray (sample positions increasing in t, firstAtOrAfter(t) giving the
// index of the first at or after t) into runs, one per cell crossed, and calls visit(begin, end,
// cell) for each in order; cell is −1 for "no grid: one run of everything". Stops early when
// visit returns false.
template <class FirstAtOrAfter, class Visit>
void forEachCellRun(const CellGrid* grid, Vec3f o, Vec3f d, float tStart, std::int64_t n,
                    FirstAtOrAfter firstAtOrAfter, Visit visit) {
  if (!grid) {
    visit(std::int64_t(0), n, std::int64_t(-1));
    return;
  }
  CellWalk walk(*grid, o, d, tStart);
  std::int64_t begin = 0;
  while (begin < n) {
    const std::int64_t cell = walk.cell();
    const float tExit = walk.tExit();
    // Past the last cell, whatever rounding left over belongs to it.
    const std::int64_t end = walk.advance() ? std::clamp(firstAtOrAfter(tExit), begin, n) : n;
    if (!visit(begin, end, cell)) return;
    begin = end;
  }
}

}  // namespace tilecast::detail
