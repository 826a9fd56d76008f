// Data derived from a volume's voxels (macrocells, blocked copies), built on first use by any
// renderer and kept with the volume, so repeated frames, one-shot renders included, build it once.
// Volume drops its cache on any mutable access; copies of a volume share it until then (they hold
// the same voxels), so whichever copy asks, the data is the same.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <mutex>
#include <utility>
#include <variant>
#include <vector>

#include "tilecast/volume.hpp"
#include "volume/blocked_voxels.hpp"
#include "volume/macrocells.hpp"

namespace tilecast {

// Thread-safe.
class VolumeCache {
 public:
  // The voxels in blocks of blockSize³. Precondition: T is the volume's voxel type.
  template <class T>
  static std::shared_ptr<const detail::BlockedVoxels<T>> blocked(const Volume& volume, int blockSize);
  // The min/max macrocell grid for empty-space skipping.
  static std::shared_ptr<const detail::Macrocells> macrocells(const Volume& volume, int cellSize);
  // Numbers a renderer worked out from the voxels and keeps with them (e.g. the sampling chosen
  // for a quality target), under a key of its own; empty when nothing is kept under it. At most
  // kMemoEntries are kept (the oldest go first).
  static std::vector<double> memo(const Volume& volume, const std::string& key);
  static void remember(const Volume& volume, const std::string& key, std::vector<double> values);
  static constexpr std::size_t kMemoEntries = 64;
  // An object a renderer derived from the voxels and keeps with them under a key of its own (e.g.
  // the empty cells of a transfer function); null when nothing is kept under it. The caller knows
  // the type it kept, and says how large it is where that is more than a few MiB. At most
  // kDerivedEntries are kept, and at most kDerivedBytes of the large, the least recently asked
  // for going first, so that a server whose transfer function changes keeps a bounded few:
  // transfer-function tables (64 KiB each), empty cells (6 bytes a macrocell: 1.5 MiB for a 512³
  // volume's) and voxel cells (a bit a voxel: 16 MiB for a 512³ volume).
  static std::shared_ptr<const void> derived(const Volume& volume, const std::string& key);
  static void keep(const Volume& volume, const std::string& key, std::shared_ptr<const void> object,
                   std::size_t bytes = 0);
  static constexpr std::size_t kDerivedEntries = 32;
  static constexpr std::size_t kDerivedBytes = std::size_t(256) << 20;

 private:
  template <class T> using BlockedPtr = std::shared_ptr<const detail::BlockedVoxels<T>>;
  using AnyBlocked = std::variant<BlockedPtr<std::uint8_t>, BlockedPtr<std::int16_t>, BlockedPtr<std::uint16_t>,
                                  BlockedPtr<float>>;

  // The volume's cache, created on first use.
  static VolumeCache& of(const Volume& volume);

  std::mutex m_mutex;
  std::vector<std::pair<int, AnyBlocked>> m_blocked;
  std::vector<std::pair<int, std::shared_ptr<const detail::Macrocells>>> m_macrocells;
  std::deque<std::pair<std::string, std::vector<double>>> m_memo;
  struct Derived {
    std::string key;
    std::shared_ptr<const void> object;
    std::size_t bytes;
  };
  std::deque<Derived> m_derived;  // most recent last
  std::size_t m_derivedBytes = 0;
};

template <class T>
std::shared_ptr<const detail::BlockedVoxels<T>> VolumeCache::blocked(const Volume& volume, int blockSize) {
  VolumeCache& cache = of(volume);
  std::lock_guard lock(cache.m_mutex);
  for (auto& [size, data] : cache.m_blocked)
    if (size == blockSize) return std::get<BlockedPtr<T>>(data);
  auto data = std::make_shared<const detail::BlockedVoxels<T>>(volume, blockSize);
  cache.m_blocked.emplace_back(blockSize, data);
  return data;
}

}  // namespace tilecast
