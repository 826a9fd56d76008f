// Data derived from a volume's voxels (macrocells, blocked copies), built on first use by any
// renderer and kept with the volume, so repeated frames, one-shot renders included, build it once.
// Volume drops its cache on any mutable access.
#pragma once

#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "macrocells.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::detail {

// Thread-safe. `volume` must be the volume that owns this cache.
class VolumeCache {
 public:
  // A BlockedVoxels<T> for the volume's type T, type-erased.
  std::shared_ptr<const void> blocked(const Volume& volume, int blockSize);
  // The min/max macrocell grid for empty-space skipping.
  std::shared_ptr<const Macrocells> macrocells(const Volume& volume, int cellSize);

 private:
  std::mutex m_mutex;
  std::vector<std::pair<int, std::shared_ptr<const void>>> m_blocked;
  std::vector<std::pair<int, std::shared_ptr<const Macrocells>>> m_macrocells;
};

}  // namespace tilecast::detail
