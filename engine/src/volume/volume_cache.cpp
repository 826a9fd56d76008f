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

std::shared_ptr<const void> VolumeCache::derived(const Volume& volume, const std::string& key) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  for (auto it = cache.m_derived.begin(); it != cache.m_derived.end(); ++it)
    if (it->key == key) {
      Derived entry = std::move(*it);
      cache.m_derived.erase(it);
      cache.m_derived.push_back(std::move(entry));
      return cache.m_derived.back().object;
    }
  return nullptr;
}

void VolumeCache::keep(const Volume& volume, const std::string& key, std::shared_ptr<const void> object,
                       std::size_t bytes) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  auto drop = [&](std::deque<Derived>::iterator it) {
    cache.m_derivedBytes -= it->bytes;
    return cache.m_derived.erase(it);
  };
  for (auto it = cache.m_derived.begin(); it != cache.m_derived.end(); ++it)
    if (it->key == key) {
      drop(it);
      break;
    }
  while (!cache.m_derived.empty() &&
         (cache.m_derived.size() >= kDerivedEntries || cache.m_derivedBytes + bytes > kDerivedBytes))
    drop(cache.m_derived.begin());
  cache.m_derived.push_back({key, std::move(object), bytes});
  cache.m_derivedBytes += bytes;
}

}  // namespace tilecast
