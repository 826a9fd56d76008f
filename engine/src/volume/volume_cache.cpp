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

std::vector<double> VolumeCache::memo(const Volume& volume, const std::string& key) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  for (const auto& [k, values] : cache.m_memo)
    if (k == key) return values;
  return {};
}

void VolumeCache::remember(const Volume& volume, const std::string& key, std::vector<double> values) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  for (auto& [k, v] : cache.m_memo)
    if (k == key) {
      v = std::move(values);
      return;
    }
  if (cache.m_memo.size() >= kMemoEntries) cache.m_memo.pop_front();
  cache.m_memo.emplace_back(key, std::move(values));
}

}  // namespace tilecast
