/// @file
/// How a volume's values are distributed: what `tilecast info` prints and what a viewer draws its
/// transfer-function editor over.
#pragma once

#include <cstdint>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast {

/// Counts of the finite voxel values in equal bins over [range.lo, range.hi]; the highest value
/// falls in the last bin. A value type.
struct ValueHistogram {
  ValueRange range;
  std::vector<std::uint64_t> counts;
  std::uint64_t nonFinite = 0;  ///< NaN and ±∞ voxels, left out of the bins

  /// The value at the lower edge of bin b (b = bins gives range.hi).
  double binStart(int b) const {
    return range.lo + (range.hi - range.lo) * double(b) / double(counts.empty() ? 1 : counts.size());
  }
};

/// One pass over the voxels in their native type. Throws std::invalid_argument unless
/// 1 ≤ bins ≤ 65536. A constant volume puts every voxel in bin 0. Thread-safe.
ValueHistogram computeHistogram(const Volume& volume, int bins);

}  // namespace tilecast
