#include "tilecast/histogram.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

namespace tilecast {

namespace {

template <class T> void count(std::span<const T> voxels, ValueHistogram& h) {
  const int bins = int(h.counts.size());
  const double scale = h.range.hi > h.range.lo ? bins / (h.range.hi - h.range.lo) : 0.0;
  for (T x : voxels) {
    const double d = double(x);
    if (!std::isfinite(d)) {
      ++h.nonFinite;
      continue;
    }
    ++h.counts[std::size_t(std::clamp(int((d - h.range.lo) * scale), 0, bins - 1))];
  }
}

}  // namespace

ValueHistogram computeHistogram(const Volume& volume, int bins) {
  if (bins < 1 || bins > 65536) throw std::invalid_argument("histogram: bins must be in 1..65536");
  ValueHistogram h;
  h.range = volume.range();
  h.counts.assign(std::size_t(bins), 0);
  switch (volume.type()) {
    case VoxelType::U8: count(volume.voxels<std::uint8_t>(), h); break;
    case VoxelType::I16: count(volume.voxels<std::int16_t>(), h); break;
    case VoxelType::U16: count(volume.voxels<std::uint16_t>(), h); break;
    case VoxelType::F32: count(volume.voxels<float>(), h); break;
  }
  return h;
}

}  // namespace tilecast
