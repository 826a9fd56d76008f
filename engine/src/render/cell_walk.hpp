// Empty-space skipping, per ray: the macrocells a ray crosses, in order, and its samples split
// into one run per cell.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/float_math.hpp"
#include "volume/macrocells.hpp"

namespace tilecast::detail {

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
