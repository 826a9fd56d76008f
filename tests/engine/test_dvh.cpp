// Dose-volume histograms: a dose ramp with closed-form answers, resampling between grids, label
// volumes, and the OpenKBP head-and-neck case against a direct computation written here.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "tilecast/dvh.hpp"
#include "tilecast/volume_io.hpp"

namespace fs = std::filesystem;
using namespace tilecast;

namespace {

Grid lineGrid(std::int64_t n, double spacingMm, double originX = 0) {
  Grid g;
  g.dims = {n, 1, 1};
  g.spacingMm = {spacingMm, spacingMm, spacingMm};
  g.originMm = {originX, 0, 0};
  return g;
}

// n voxels along x with dose = slope × index, all in structure bit 0.
std::pair<Volume, Volume> ramp(std::int64_t n, double slope, double spacingMm) {
  Volume dose(lineGrid(n, spacingMm), VoxelType::F32), mask(lineGrid(n, spacingMm), VoxelType::U16);
  for (std::int64_t i = 0; i < n; ++i) {
    dose.setValue(i, 0, 0, slope * double(i));
    mask.setValue(i, 0, 0, 1);
  }
  return {dose, mask};
}

}  // namespace

TEST_CASE("percentiles interpolate linearly at rank p/100·(n − 1), as numpy's default", "[dvh]") {
  const std::vector<double> v{1, 2, 3, 4};
  // np.percentile([1,2,3,4], [0, 1, 50, 99, 100]) = [1, 1.03, 2.5, 3.97, 4]
  CHECK(percentile(v, 0) == 1);
  CHECK(percentile(v, 1) == Approx(1.03));
  CHECK(percentile(v, 50) == Approx(2.5));
  CHECK(percentile(v, 99) == Approx(3.97));
  CHECK(percentile(v, 100) == 4);
  CHECK(std::isnan(percentile(std::vector<double>{}, 50)));
}

TEST_CASE("a dose ramp through a box has Dx, Vx and the mean in closed form", "[dvh]") {
  // 100 voxels of 1 mm³ with doses 0, 0.5, ..., 49.5 Gy: sorted dose at rank r is 0.5 r, so
  // Dx = 0.5 · (100 − x)/100 · 99, the mean is 0.5 · 49.5, and V_t = share of doses ≥ t.
  auto [dose, mask] = ramp(100, 0.5, 1.0);
  DvhOptions options;
  options.vGy = {20, 10.25, 60};
  std::vector<StructureDvh> dvh = computeDvh(dose, mask, {StructureEncoding::Bitmask, {"box"}}, options);
  REQUIRE(dvh.size() == 1);
  const StructureDvh& d = dvh[0];
  CHECK(d.name == "box");
  CHECK(d.voxels == 100);
  CHECK(d.volumeCc == Approx(0.1));
  CHECK(d.minGy == 0);
  CHECK(d.maxGy == Approx(49.5));
  CHECK(d.meanGy == Approx(24.75));
  auto dx = [](double x) { return 0.5 * (100 - x) / 100 * 99; };
  CHECK(d.d99Gy == Approx(dx(99)));
  CHECK(d.d98Gy == Approx(dx(98)));
  CHECK(d.d95Gy == Approx(dx(95)));
  CHECK(d.d50Gy == Approx(dx(50)));
  CHECK(d.d2Gy == Approx(dx(2)));
  CHECK(d.d1Gy == Approx(dx(1)));
  // 0.1 cc is 100 voxels of 1 mm³, the whole box: percentile 100 − 100·100/100 = 0, the minimum.
  CHECK(d.d01ccGy == 0);
  REQUIRE(d.v.size() == 3);
  CHECK(d.v[0].percent == Approx(60));  // doses 20 .. 49.5: indices 40..99
  CHECK(d.v[0].cc == Approx(0.06));
  CHECK(d.v[1].percent == Approx(79));  // doses >= 10.25: indices 21..99
  CHECK(d.v[2].percent == 0);
}

TEST_CASE("D0.1cc counts round(100 mm³ / voxel volume) voxels, halves to even as numpy", "[dvh]") {
  // 2 mm voxels are 8 mm³: 100/8 = 12.5 rounds to 12 voxels, so D0.1cc is the percentile
  // 100 − 100·12/200 = 94 of doses 0..199: rank 0.94 · 199 = 187.06.
  auto [dose, mask] = ramp(200, 1.0, 2.0);
  std::vector<StructureDvh> dvh = computeDvh(dose, mask, {});
  REQUIRE(dvh.size() == 1);
  CHECK(dvh[0].name == "bit 0");
  CHECK(dvh[0].d01ccGy == Approx(187.06));
  CHECK(dvh[0].volumeCc == Approx(1.6));
}

TEST_CASE("a dose on another grid is sampled trilinearly at structure centres, 0 Gy outside it", "[dvh]") {
  // Dose = x mm on a 2 mm grid with centres at x = 0, 2, ..., 18 (cells -1..19); the structure's
  // 1 mm voxels at x = 0.5 .. 24.5: linear inside is exact, 18.5 clamps to the last centre's 18,
  // and the six at 19.5 .. 24.5 lie outside the cells, 0 Gy.
  Volume dose(lineGrid(10, 2.0), VoxelType::F32);
  for (std::int64_t i = 0; i < 10; ++i) dose.setValue(i, 0, 0, 2.0 * double(i));
  Grid sg = lineGrid(25, 1.0, 0.5);
  Volume mask(sg, VoxelType::U8);
  for (std::int64_t i = 0; i < 25; ++i) mask.setValue(i, 0, 0, 1);
  std::vector<StructureDvh> dvh = computeDvh(dose, mask, {});
  REQUIRE(dvh.size() == 1);
  CHECK(dvh[0].voxels == 25);
  CHECK(dvh[0].voxelsOutsideDose == 6);
  CHECK(dvh[0].maxGy == Approx(18));
  CHECK(dvh[0].sortedDosesGy[6] == Approx(0.5));
  CHECK(dvh[0].sortedDosesGy[6 + 18] == Approx(18.0));
}

TEST_CASE("a label volume reports each label, named ones even when empty", "[dvh]") {
  Grid g = lineGrid(6, 1.0);
  Volume dose(g, VoxelType::F32), labels(g, VoxelType::U8);
  const int label[] = {0, 1, 1, 2, 2, 2};
  for (int i = 0; i < 6; ++i) {
    dose.setValue(i, 0, 0, 10.0 * i);
    labels.setValue(i, 0, 0, label[i]);
  }
  StructureMasks masks{StructureEncoding::Labels, {"one", "two", "three"}};
  std::vector<StructureDvh> dvh = computeDvh(dose, labels, masks);
  REQUIRE(dvh.size() == 3);
  CHECK(dvh[0].name == "one");
  CHECK(dvh[0].meanGy == Approx(15));
  CHECK(dvh[1].voxels == 3);
  CHECK(dvh[1].minGy == Approx(30));
  CHECK(dvh[2].name == "three");
  CHECK(dvh[2].voxels == 0);
  CHECK(std::isnan(dvh[2].meanGy));
  std::vector<double> at{0, 25, 60};
  CHECK(cumulativeDvh(dvh[1], at) == std::vector<double>{100, 100, 0});
}

TEST_CASE("the OpenKBP head-and-neck DVH matches a direct computation over its voxels", "[dvh][data]") {
  fs::path dir = fs::path(TILECAST_SHARED_DATA) / "hn-ct-dose";
  if (!fs::is_directory(dir)) {
    WARN("skipped: " << dir << " not found");
    return;
  }
  Volume dose = loadVolume(dir / "dose_Gy_128x128x128_float32.raw.nhdr");
  Volume bits = loadVolume(dir / "structures_bitmask_128x128x128_uint16.raw.nhdr");
  // Bit names from ../shared/data/README.md; voxel counts from hn-ct-dose/SOURCE.txt.
  const std::vector<std::string> names{"Brainstem", "SpinalCord", "RightParotid", "LeftParotid", "Esophagus",
                                       "Larynx",    "Mandible",   "PTV56",        "PTV63",       "PTV70"};
  const std::int64_t counts[] = {795, 596, 1094, 976, 299, 207, 2201, 25423, 11220, 4150};
  DvhOptions options;
  options.vGy = {20, 50, 70};
  std::vector<StructureDvh> dvh = computeDvh(dose, bits, {StructureEncoding::Bitmask, names}, options);
  REQUIRE(dvh.size() == 10);
  const double voxelMm3 = 3.906 * 3.906 * 2.5;
  auto d = dose.voxels<float>();
  auto m = bits.voxels<std::uint16_t>();
  for (int b = 0; b < 10; ++b) {
    INFO(names[std::size_t(b)]);
    // The direct computation: gather, partial-sort for each order statistic, sum in long double.
    std::vector<double> x;
    long double sum = 0;
    for (std::size_t i = 0; i < m.size(); ++i)
      if (m[i] >> b & 1) x.push_back(d[i]), sum += d[i];
    auto at = [&](double p) {
      double rank = p / 100 * double(x.size() - 1);
      auto lo = std::size_t(rank);
      std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(lo), x.end());
      double a = x[lo];
      double c = lo + 1 < x.size() ? *std::min_element(x.begin() + std::ptrdiff_t(lo) + 1, x.end()) : a;
      return a + (rank - double(lo)) * (c - a);
    };
    const StructureDvh& s = dvh[std::size_t(b)];
    CHECK(s.name == names[std::size_t(b)]);
    CHECK(s.voxels == counts[b]);
    CHECK(std::int64_t(x.size()) == counts[b]);
    CHECK(s.volumeCc == Approx(double(counts[b]) * voxelMm3 / 1000));
    CHECK(s.meanGy == Approx(double(sum / (long double)x.size())).epsilon(1e-9));
    CHECK(s.minGy == *std::min_element(x.begin(), x.end()));
    CHECK(s.maxGy == *std::max_element(x.begin(), x.end()));
    CHECK(s.d99Gy == Approx(at(1)).epsilon(1e-12));
    CHECK(s.d95Gy == Approx(at(5)).epsilon(1e-12));
    CHECK(s.d50Gy == Approx(at(50)).epsilon(1e-12));
    CHECK(s.d2Gy == Approx(at(98)).epsilon(1e-12));
    // 100 / 38.14 mm³ = 2.62 rounds to 3 voxels.
    CHECK(s.d01ccGy == Approx(at(100 - 100.0 * 3 / double(x.size()))).epsilon(1e-12));
    auto v20 = double(std::count_if(x.begin(), x.end(), [](double y) { return y >= 20; }));
    CHECK(s.v[0].percent == Approx(100 * v20 / double(x.size())));
  }
  // The plan prescribes 70 Gy to PTV70: its median dose is near it, the cord's maximum far below.
  CHECK(dvh[9].d50Gy == Approx(70).margin(3));
  CHECK(dvh[1].maxGy < 50);
}
