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
      m_d[a] = da[a];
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
    const int a = exitAxis();
    if (m_step[a] == 0) return false;
    m_idx[a] += m_step[a];
    if (m_idx[a] < 0 || m_idx[a] >= m_grid->n[a]) return false;
    m_tNext[a] = faceCrossing(a);
    return true;
  }
  // Where the ray leaves the cube of cells less than `reach` (≥ 1) from the current one on every
  // axis, and the axis it leaves by; reach 1 is the current cell (tExit()).
  struct CubeExit {
    float t;
    int axis;
  };
  TILECAST_HOT CubeExit cubeExit(int reach) const {
    CubeExit out{INFINITY, 0};
    for (int a = 0; a < 3; ++a) {
      if (m_step[a] == 0) continue;
      const float t = crossingOut(a, m_idx[a] + m_step[a] * (reach - 1));
      if (t < out.t) out = {t, a};
    }
    return out;
  }
  // Moves to the first cell past that cube, in exactly the state advance() would reach there:
  // reach cells on along the axis the ray leaves by, and on each other axis b the cell that
  // advance() would be in, the one whose crossings (computed as advance() computes them, ties
  // going to the lower axis as in advance()) bracket the exit. False once the ray has left the
  // grid.
  TILECAST_HOT bool leap(int reach, CubeExit exit) {
    if (!(exit.t < INFINITY)) return false;
    const int a = exit.axis;
    for (int b = 0; b < 3; ++b) {
      if (b == a || m_step[b] == 0) continue;
      // Whether advance() crosses a face of axis b at t before the exit's crossing.
      auto before = [&](float t) { return t < exit.t || (t == exit.t && b < a); };
      const int s = m_step[b];
      // Start from the cell of the exit point; rounding puts it at most a cell or so off.
      std::int64_t i = std::clamp(m_grid->indexOf(m_o[b] + exit.t * m_d[b], b), m_idx[b] - (reach - 1),
                                  m_idx[b] + (reach - 1));
      while (before(crossingOut(b, i))) {
        i += s;
        if (i < 0 || i >= m_grid->n[b]) return false;  // the ray leaves the grid by axis b first
      }
      while (i != m_idx[b] && !before(crossingOut(b, i - s))) i -= s;
      m_idx[b] = i;
      m_tNext[b] = faceCrossing(b);
    }
    m_idx[a] += m_step[a] * reach;
    if (m_idx[a] < 0 || m_idx[a] >= m_grid->n[a]) return false;
    m_tNext[a] = faceCrossing(a);
    return true;
  }

 private:
  TILECAST_HOT int exitAxis() const {
    return m_tNext[0] <= m_tNext[1] ? (m_tNext[0] <= m_tNext[2] ? 0 : 2) : (m_tNext[1] <= m_tNext[2] ? 1 : 2);
  }
  float faceCrossing(int a) const { return crossingOut(a, m_idx[a]); }
  // Where the ray leaves cell i of axis a (the same float arithmetic for every caller).
  TILECAST_HOT float crossingOut(int a, std::int64_t i) const {
    if (m_step[a] == 0) return INFINITY;
    return (m_grid->lowerFace(i + (m_step[a] > 0)) - m_o[a]) * m_invD[a];
  }
  const CellGrid* m_grid;
  float m_o[3], m_d[3], m_invD[3], m_tNext[3];
  std::int64_t m_idx[3];
  int m_step[3];
};

// Splits the n points of a ray (sample positions increasing in t, firstAtOrAfter(t) giving the
// index of the first at or after t) into runs, one per cell crossed, and calls visit(begin, end,
// cell) for each in order; cell is −1 for "no grid: one run of everything". Stops early when
// visit returns false. With `reach` (EmptyCells::reach(), for a visitor that only asks whether a
// run's cell is empty, never looks across a face) a run takes in the whole cube around its cell
// whose cells are all empty or all not: visit(begin, end, cell) then covers every sample up to
// where the ray leaves the cube, all of them in cells as empty as `cell`.
template <class FirstAtOrAfter, class Visit>
void forEachCellRun(const CellGrid* grid, Vec3f o, Vec3f d, float tStart, std::int64_t n,
                    FirstAtOrAfter firstAtOrAfter, Visit visit, const std::uint8_t* reach = nullptr) {
  if (!grid) {
    visit(std::int64_t(0), n, std::int64_t(-1));
    return;
  }
  CellWalk walk(*grid, o, d, tStart);
  std::int64_t begin = 0;
  while (begin < n) {
    const std::int64_t cell = walk.cell();
    const int leap = reach ? reach[cell] : 0;
    float tExit;
    bool more;
    if (leap > 1) {
      const CellWalk::CubeExit exit = walk.cubeExit(leap);
      tExit = exit.t;
      more = walk.leap(leap, exit);
    } else {
      tExit = walk.tExit();
      more = walk.advance();
    }
    // Past the last cell, whatever rounding left over belongs to it.
    const std::int64_t end = more ? std::clamp(firstAtOrAfter(tExit), begin, n) : n;
    if (!visit(begin, end, cell)) return;
    begin = end;
  }
}

}  // namespace tilecast::detail
