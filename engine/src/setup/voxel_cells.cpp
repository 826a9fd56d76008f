#include "setup/voxel_cells.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "setup/empty_cells.hpp"
#include "volume/volume_cache.hpp"
#include "volume/voxel_dispatch.hpp"

namespace tilecast::detail {

namespace {

// A voxel's label: the count of opaque entries before the entries a lookup of a value near it
// reads, when the count after them is the same (the table is transparent there), else kVisible.
// A cell is empty exactly when its eight corners have one label that is not kVisible: the labels'
// two counts are monotone in the value, so the corners' lowest count before equals their highest
// count after only if every corner has both equal to it, and that is EmptyCells' test on the
// corners' range.
constexpr std::uint16_t kVisible = 0xFFFF;

std::uint16_t same(std::uint16_t a, std::uint16_t b) { return a == b ? a : kVisible; }

// The largest finite magnitude among the voxels.
template <class T> float largestMagnitude(const T* data, std::int64_t count) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, count, 1 << 16), 0.f,
      [&](const tbb::blocked_range<std::int64_t>& r, float m) {
        if constexpr (std::is_integral_v<T>) {
          std::int64_t largest = 0;
          for (std::int64_t i = r.begin(); i < r.end(); ++i) largest = std::max(largest, std::abs(std::int64_t(data[i])));
          return std::max(m, float(largest));
        } else {
          for (std::int64_t i = r.begin(); i < r.end(); ++i) {
            const float v = std::fabs(float(data[i]));
            if (v <= std::numeric_limits<float>::max()) m = std::max(m, v);  // NaN and ∞ fail
          }
          return m;
        }
      },
      [](float a, float b) { return std::max(a, b); });
}

}  // namespace

VoxelCells::VoxelCells(const Volume& volume, const TfTable& table) : m_prefix(table.opaquePrefix()) {
  const auto& d = volume.grid().dims;
  const std::int64_t nx = d[0], ny = d[1], nz = d[2];
  m_rowWords = (nx + 31) / 32;
  m_sliceWords = m_rowWords * ny;
  m_words.assign(std::size_t(m_sliceWords * nz), 0);
  // Cells per axis, and the offset of a cell's second corner (0 on an axis of one voxel).
  const std::int64_t cx = std::max<std::int64_t>(nx - 1, 1), cy = std::max<std::int64_t>(ny - 1, 1),
                     cz = std::max<std::int64_t>(nz - 1, 1);
  const std::int64_t dx = nx > 1, dy = ny > 1, dz = nz > 1;
  std::atomic<std::int64_t> empty{0};
  withVoxelType(volume.type(), [&](auto type) {
    using T = decltype(type);
    const T* data = volume.voxels<T>().data();
    // Macrocells' widening (a trilinear sample in float lands a few ulps outside its corners'
    // range), with the largest magnitude of the volume, which bounds every cell's.
    const float slack = 4e-6f * largestMagnitude(data, nx * ny * nz);
    auto labelOf = [&](float v) {
      if (!(std::fabs(v) <= std::numeric_limits<float>::max())) return kVisible;  // NaN, ±∞
      const TfTable::EntrySpan read = table.entriesRead(v - slack, v + slack);
      const std::uint32_t before = m_prefix[std::size_t(read.first)], after = m_prefix[std::size_t(read.last) + 1];
      return before == after ? std::uint16_t(before) : kVisible;
    };
    // 8- and 16-bit voxels: every value's label once.
    std::vector<std::uint16_t> lut;
    constexpr bool kSmall = std::is_integral_v<T> && sizeof(T) <= 2;
    if constexpr (kSmall) {
      lut.resize(std::size_t(1) << (8 * sizeof(T)));
      for (std::size_t i = 0; i < lut.size(); ++i)
        lut[i] = labelOf(float(T(std::int64_t(std::numeric_limits<T>::min()) + std::int64_t(i))));
    }
    auto label = [&](T v) {
      if constexpr (kSmall) return lut[std::size_t(std::int64_t(v) - std::int64_t(std::numeric_limits<T>::min()))];
      else return labelOf(float(v));
    };
    // Slabs of cells a task: each task labels one slice of voxels more than it has slabs.
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, cz, 8), [&](const tbb::blocked_range<std::int64_t>& r) {
      // Per slice of voxels, the labels of its cells' four corners in that slice, as one.
      std::vector<std::uint16_t> rowBuffer(static_cast<std::size_t>(nx)), belowBuffer(static_cast<std::size_t>(cx * (cy + 1)));
      std::vector<std::uint16_t> front(static_cast<std::size_t>(cx * cy)), back(front.size()), cellBuffer(front.size());
      std::uint16_t* row = rowBuffer.data();
      std::uint16_t* below = belowBuffer.data();
      auto slice = [&](std::int64_t k, std::uint16_t* out) {
        for (std::int64_t j = 0; j < ny; ++j) {
          const T* v = data + volume.index(0, j, k);
          for (std::int64_t i = 0; i < nx; ++i) row[i] = label(v[i]);
          std::uint16_t* b = below + j * cx;
          for (std::int64_t i = 0; i < cx; ++i) b[i] = same(row[i], row[i + dx]);
        }
        for (std::int64_t c = 0; c < cx * cy; ++c) out[c] = same(below[c], below[c + dy * cx]);
      };
      std::int64_t emptyHere = 0;
      slice(r.begin(), front.data());
      for (std::int64_t k = r.begin(); k < r.end(); ++k) {
        if (dz) slice(k + 1, back.data());
        const std::uint16_t* near = front.data();
        const std::uint16_t* far = dz ? back.data() : near;
        std::uint16_t* cell = cellBuffer.data();
        for (std::int64_t c = 0; c < cx * cy; ++c) {
          cell[c] = same(near[c], far[c]);
          emptyHere += cell[c] != kVisible;
        }
        std::uint32_t* words = m_words.data() + k * m_sliceWords;
        for (std::int64_t j = 0; j < cy; ++j) {
          const std::uint16_t* line = cell + j * cx;
          for (std::int64_t w = 0; w * 32 < cx; ++w) {
            const std::int64_t n = std::min<std::int64_t>(32, cx - w * 32);
            std::uint32_t bits = 0;
            for (std::int64_t b = 0; b < n; ++b) bits |= std::uint32_t(line[w * 32 + b] == kVisible) << b;
            words[j * m_rowWords + w] = bits;
          }
        }
        if (dz) std::swap(front, back);
      }
      empty += emptyHere;
    });
  });
  m_emptyFraction = double(empty.load()) / double(cx * cy * cz);
}

std::shared_ptr<const VoxelCells> voxelCellsOf(const Volume& volume, const TfTable& table, VoxelCellsWhen when) {
  const std::vector<std::uint32_t> prefix = table.opaquePrefix();
  const std::string transparency = transparencyKey(table, prefix), key = "voxel cells " + transparency;
  if (auto kept = std::static_pointer_cast<const VoxelCells>(VolumeCache::derived(volume, key));
      kept && kept->opaquePrefix() == prefix)
    return kept;
  if (when == VoxelCellsWhen::IfKept) return nullptr;
  if (when == VoxelCellsWhen::SecondAsk) {
    // The first ask leaves the prefix behind; a later one with the same prefix builds.
    const std::string asked = "voxel cells asked " + transparency;
    auto before = std::static_pointer_cast<const std::vector<std::uint32_t>>(VolumeCache::derived(volume, asked));
    if (!before || *before != prefix) {
      VolumeCache::keep(volume, asked, std::make_shared<const std::vector<std::uint32_t>>(prefix));
      return nullptr;
    }
  }
  auto cells = std::make_shared<const VoxelCells>(volume, table);
  VolumeCache::keep(volume, key, cells, cells->bytes());
  return cells;
}

}  // namespace tilecast::detail
