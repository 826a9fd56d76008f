#include "volume/macrocells.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <tbb/parallel_for.h>

#include "volume/voxel_dispatch.hpp"

namespace tilecast::detail {

Macrocells::Macrocells(const Volume& volume, int cellSize) {
  const auto& d = volume.grid().dims;
  m_grid.size = cellSize;
  m_grid.invSize = 1.f / float(cellSize);
  for (int a = 0; a < 3; ++a) m_grid.n[a] = (d[a] + cellSize - 1) / cellSize;
  const std::int64_t* cells = m_grid.n;
  const std::size_t n = std::size_t(m_grid.count());
  m_min.assign(n, std::numeric_limits<float>::infinity());
  m_max.assign(n, -std::numeric_limits<float>::infinity());
  // One slab of cells per task: cells of different slabs never share an entry.
  tbb::parallel_for(std::int64_t(0), cells[2], [&](std::int64_t cz) {
    for (std::int64_t cy = 0; cy < cells[1]; ++cy)
      for (std::int64_t cx = 0; cx < cells[0]; ++cx) {
        const std::int64_t c[3] = {cx, cy, cz};
        std::int64_t lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::max<std::int64_t>(c[a] * cellSize - 1, 0);
          hi[a] = std::min<std::int64_t>((c[a] + 1) * cellSize, d[a] - 1);  // inclusive, with apron
        }
        float mn = std::numeric_limits<float>::infinity(), mx = -mn;
        withVoxelType(volume.type(), [&](auto type) {
          using T = decltype(type);
          const T* data = volume.voxels<T>().data();
          bool nan = false;
          for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
            for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
              const T* row = data + volume.index(0, j, k);
              for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
                const float v = float(row[i]);
                if constexpr (std::is_floating_point_v<T>) nan |= v != v;
                mn = std::min(mn, v);  // NaN compares false and leaves both alone
                mx = std::max(mx, v);
              }
            }
          if (nan) {
            mn = -std::numeric_limits<float>::infinity();
            mx = std::numeric_limits<float>::infinity();
          }
        });
        // A trilinear sample in float can land a few ulps outside its corners' range (three
        // rounded lerps); widen by more than that so the range bounds every sample. A constant
        // cell interpolates exactly.
        const float slack = mn < mx ? 4e-6f * std::max(std::fabs(mn), std::fabs(mx)) : 0.f;
        const std::size_t idx = std::size_t(cx + cells[0] * (cy + cells[1] * cz));
        m_min[idx] = mn - slack;
        m_max[idx] = mx + slack;
      }
  });
}

}  // namespace tilecast::detail
