// Voxels stored in small cubic blocks, addressed through per-axis tables (Hancock & Hubbold):
// offset(x, y, z) = Tx[x] + Ty[y] + Tz[z]. A trilinear sample and its gradient taps then touch
// one or two blocks instead of up to eight distant rows and slices.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast::detail {

template <class T> class BlockedVoxels {
 public:
  // Copies `volume` (which must hold T voxels) into blocks of blockSize³ voxels.
  BlockedVoxels(const Volume& volume, int blockSize);

  const T* data() const { return m_data.data(); }
  // Tables with one entry past the last voxel, repeating it, so that the +1 neighbour of the last
  // voxel clamps to the edge with no branch.
  const std::int64_t* table(int axis) const { return m_tables[axis].data(); }
  int blockSize() const { return m_blockSize; }
  std::size_t bytes() const { return m_data.size() * sizeof(T); }

 private:
  int m_blockSize;
  std::vector<T> m_data;
  std::vector<std::int64_t> m_tables[3];
};

template <class T>
BlockedVoxels<T>::BlockedVoxels(const Volume& volume, int blockSize) : m_blockSize(blockSize) {
  const auto& d = volume.grid().dims;
  const std::int64_t b = blockSize, b3 = b * b * b;
  std::int64_t blocks[3];
  for (int a = 0; a < 3; ++a) blocks[a] = (d[a] + b - 1) / b;
  m_data.assign(std::size_t(blocks[0] * blocks[1] * blocks[2] * b3), T{});
  // Within a block x runs fastest, then y, then z; blocks are ordered the same way.
  const std::int64_t within[3] = {1, b, b * b};
  const std::int64_t across[3] = {b3, blocks[0] * b3, blocks[0] * blocks[1] * b3};
  for (int a = 0; a < 3; ++a) {
    m_tables[a].resize(std::size_t(d[a] + 1));
    for (std::int64_t i = 0; i < d[a]; ++i) m_tables[a][std::size_t(i)] = (i / b) * across[a] + (i % b) * within[a];
    m_tables[a][std::size_t(d[a])] = m_tables[a][std::size_t(d[a] - 1)];
  }
  auto src = volume.voxels<T>();
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j) {
      std::int64_t row = m_tables[1][std::size_t(j)] + m_tables[2][std::size_t(k)];
      const T* in = src.data() + volume.index(0, j, k);
      for (std::int64_t i = 0; i < d[0]; ++i) m_data[std::size_t(row + m_tables[0][std::size_t(i)])] = in[i];
    }
}

}  // namespace tilecast::detail
