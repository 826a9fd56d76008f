#include "macrocells.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

namespace tilecast::detail {

Macrocells::Macrocells(const Volume& volume, int cellSize) : m_cellSize(cellSize) {
  const auto& d = volume.grid().dims;
  for (int a = 0; a < 3; ++a) m_cells[a] = (d[a] + cellSize - 1) / cellSize;
  const std::size_t n = std::size_t(m_cells[0] * m_cells[1] * m_cells[2]);
  m_min.assign(n, std::numeric_limits<float>::infinity());
  m_max.assign(n, -std::numeric_limits<float>::infinity());
  // One slab of cells per task: cells of different slabs never share an entry.
  tbb::parallel_for(std::int64_t(0), m_cells[2], [&](std::int64_t cz) {
    for (std::int64_t cy = 0; cy < m_cells[1]; ++cy)
      for (std::int64_t cx = 0; cx < m_cells[0]; ++cx) {
        const std::int64_t c[3] = {cx, cy, cz};
        std::int64_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::max<std::int64_t>(c[a] * cellSize - 1, 0);
          hi[a] = std::min<std::int64_t>((c[a] + 1) * cellSize, d[a] - 1);  // inclusive, with apron
        }
        float mn = std::numeric_limits<float>::infinity(), mx = -mn;
        for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
          for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
            for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
              const float v = float(volume.value(i, j, k));
              if (std::isnan(v)) {
                mn = -std::numeric_limits<float>::infinity();
                mx = std::numeric_limits<float>::infinity();
              } else {
                mn = std::min(mn, v);
                mx = std::max(mx, v);
              }
            }
        const std::size_t idx = std::size_t(cx + m_cells[0] * (cy + m_cells[1] * cz));
        m_min[idx] = mn;
        m_max[idx] = mx;
      }
  });
}

EmptyCells::EmptyCells(const Macrocells& cells, const TfTable& table)
    : m_cellSize(cells.cellSize()), m_invCellSize(1.f / float(cells.cellSize())) {
  for (int a = 0; a < 3; ++a) m_cells[a] = cells.cells()[a];
  const std::vector<std::uint32_t> prefix = table.opaquePrefix();
  m_empty.assign(std::size_t(cells.cellCount()), 0);
  for (std::int64_t c = 0; c < cells.cellCount(); ++c) {
    const float lo = cells.minOf(c), hi = cells.maxOf(c);
    if (!(lo <= hi) || std::isinf(lo) || std::isinf(hi)) continue;
    // The lookups of any value in [lo, hi] read entries from index(lo) to index(hi) + 1; one more
    // on each side absorbs float rounding in the index computation.
    const int i0 = std::max(table.indexOf(lo) - 1, 0);
    const int i1 = std::min(table.indexOf(hi) + 2, TfTable::kEntries);
    m_empty[std::size_t(c)] = prefix[std::size_t(i1) + 1] - prefix[std::size_t(i0)] == 0;
  }
}

double EmptyCells::fractionEmpty() const {
  if (m_empty.empty()) return 0;
  return double(std::count(m_empty.begin(), m_empty.end(), 1)) / double(m_empty.size());
}

}  // namespace tilecast::detail
