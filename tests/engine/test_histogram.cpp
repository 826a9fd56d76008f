// Value histograms: every finite voxel in one bin, the maximum in the last, NaN counted apart.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>

#include "tilecast/histogram.hpp"

using namespace tilecast;

TEST_CASE("a ramp's values fall into equal bins, the maximum into the last", "[engine][histogram]") {
  Grid g;
  g.dims = {10, 1, 1};
  Volume v(g, VoxelType::F32);
  for (int i = 0; i < 10; ++i) v.setValue(i, 0, 0, i);
  v.updateRange();
  const ValueHistogram h = computeHistogram(v, 3);
  CHECK(h.counts == std::vector<std::uint64_t>{3, 3, 4});  // [0, 3), [3, 6), [6, 9]
  CHECK(h.binStart(1) == Approx(3));
  CHECK(h.binStart(3) == Approx(9));
}

TEST_CASE("non-finite voxels are counted apart; a constant volume fills bin 0", "[engine][histogram]") {
  Grid g;
  g.dims = {4, 1, 1};
  Volume v(g, VoxelType::F32);
  v.voxels<float>()[1] = NAN;
  v.voxels<float>()[2] = INFINITY;
  v.updateRange();
  const ValueHistogram h = computeHistogram(v, 8);
  CHECK(h.nonFinite == 2);
  CHECK(h.counts[0] == 2);
  CHECK(std::accumulate(h.counts.begin(), h.counts.end(), std::uint64_t(0)) == 2);
  CHECK_THROWS_AS(computeHistogram(v, 0), std::invalid_argument);
}
