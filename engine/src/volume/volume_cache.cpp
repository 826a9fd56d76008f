#include "volume/volume_cache.hpp"

namespace tilecast {

VolumeCache& VolumeCache::of(const Volume& volume) {
  // Creation is rare; one lock for all volumes keeps concurrent first renders safe.
  static std::mutex creating;
  std::lock_guard lock(creating);
  if (!volume.m_cache) volume.m_cache = std::make_shared<VolumeCache>();
  return *volume.m_cache;
}

std::shared_ptr<const detail::Macrocells> VolumeCache::macrocells(const Volume& volume, int cellSize) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  for (auto& [size, cells] : cache.m_macrocells)
    if (size == cellSize) return cells;
  auto cells = std::make_shared<const detail::Macrocells>(volume, cellSize);
  cache.m_macrocells.emplace_back(cellSize, cells);
  return cells;
}

}  // namespace tilecast
