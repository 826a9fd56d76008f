#include "volume_cache.hpp"

#include "blocked_voxels.hpp"
#include "voxel_dispatch.hpp"

namespace tilecast::detail {

std::shared_ptr<const void> VolumeCache::blocked(const Volume& volume, int blockSize) {
  std::lock_guard lock(m_mutex);
  for (auto& [size, data] : m_blocked)
    if (size == blockSize) return data;
  std::shared_ptr<const void> data = withVoxelType(volume.type(), [&](auto t) -> std::shared_ptr<const void> {
    return std::make_shared<BlockedVoxels<decltype(t)>>(volume, blockSize);
  });
  m_blocked.emplace_back(blockSize, data);
  return data;
}

std::shared_ptr<const Macrocells> VolumeCache::macrocells(const Volume& volume, int cellSize) {
  std::lock_guard lock(m_mutex);
  for (auto& [size, cells] : m_macrocells)
    if (size == cellSize) return cells;
  auto cells = std::make_shared<const Macrocells>(volume, cellSize);
  m_macrocells.emplace_back(cellSize, cells);
  return cells;
}

}  // namespace tilecast::detail
