// The macrocell walk: space leaping visits exactly the runs of the cell-by-cell walk.
#include <catch2/catch.hpp>

#include <random>
#include <tuple>
#include <vector>

#include "render/cell_walk.hpp"
#include "setup/empty_cells.hpp"
#include "tilecast/phantom.hpp"
#include "volume/volume_cache.hpp"

using namespace tilecast;
using namespace tilecast::detail;

namespace {

CellGrid gridOf(std::int64_t nx, std::int64_t ny, std::int64_t nz, int size) {
  CellGrid g;
  g.size = size;
  g.invSize = 1.f / float(size);
  g.n[0] = nx, g.n[1] = ny, g.n[2] = nz;
  return g;
}

// Random emptiness: a few solid blobs in empty space, or scattered cells.
std::vector<std::uint8_t> randomEmptiness(const CellGrid& g, std::mt19937& rng, double scatter) {
  std::vector<std::uint8_t> empty(std::size_t(g.count()), 1);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<std::int64_t> x(0, g.n[0] - 1), y(0, g.n[1] - 1), z(0, g.n[2] - 1);
  for (int blob = 0; blob < 3; ++blob) {
    const std::int64_t cx = x(rng), cy = y(rng), cz = z(rng);
    for (std::int64_t k = std::max<std::int64_t>(0, cz - 1); k <= std::min(g.n[2] - 1, cz + 1); ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, cy - 1); j <= std::min(g.n[1] - 1, cy + 1); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, cx - 2); i <= std::min(g.n[0] - 1, cx + 2); ++i)
          empty[std::size_t(i + g.n[0] * (j + g.n[1] * k))] = 0;
  }
  for (auto& e : empty)
    if (u(rng) < scatter) e = 0;
  return empty;
}

// A ray from a random point of a 12 × 9 × 10 grid of `size`-voxel cells in a random direction
// (axis-aligned and diagonal ones included, where face crossings tie), with 400 samples a random
// step apart.
struct TestRay {
  static constexpr std::int64_t kSamples = 400;
  Vec3f o, d;
  float step;
  std::int64_t firstAtOrAfter(float t) const {
    const float k = std::ceil(t / step);
    return k <= 0.f ? std::int64_t(0) : k >= float(kSamples) ? kSamples : std::int64_t(k);
  }
};
TestRay randomRay(std::mt19937& rng, int trial, int size) {
  std::uniform_real_distribution<float> u(0, 1), dir(-1, 1);
  const float ext[3] = {float(12 * size), float(9 * size), float(10 * size)};
  TestRay r;
  r.o = {u(rng) * ext[0] - 0.5f, u(rng) * ext[1] - 0.5f, u(rng) * ext[2] - 0.5f};
  r.d = {dir(rng), dir(rng), dir(rng)};
  if (trial % 7 == 0) r.d = {1, 0, 0};
  if (trial % 7 == 1) r.d = {0.5f, -0.5f, 0.5f};
  if (trial % 7 == 2) r.d = {0, 1, 0};
  r.step = 0.3f + u(rng);
  return r;
}

// The chessboard distance from cell (i, j, k) to the nearest cell c with wanted(c), capped at
// EmptyCells::kMaxReach: what the reach transforms compute, by brute force.
template <class Wanted>
std::int64_t nearestBruteForce(const CellGrid& g, std::int64_t i, std::int64_t j, std::int64_t k, Wanted wanted) {
  std::int64_t best = EmptyCells::kMaxReach;
  for (std::int64_t c = 0; c < g.count(); ++c) {
    if (!wanted(c)) continue;
    const std::int64_t ci = c % g.n[0], cj = c / g.n[0] % g.n[1], ck = c / (g.n[0] * g.n[1]);
    best = std::min(best, std::max({std::abs(ci - i), std::abs(cj - j), std::abs(ck - k)}));
  }
  return best;
}

}  // namespace

TEST_CASE("the chessboard reach is the distance to the nearest non-empty cell", "[engine][skip]") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const CellGrid g = gridOf(7 + trial % 5, 5 + trial % 3, 6, 8);
    const auto empty = randomEmptiness(g, rng, trial % 2 ? 0.01 : 0.0);
    const auto reach = chessboardReach(g, empty);
    for (std::int64_t k = 0; k < g.n[2]; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j)
        for (std::int64_t i = 0; i < g.n[0]; ++i) {
          const auto nonEmpty = [&](std::int64_t c) { return !empty[std::size_t(c)]; };
          REQUIRE(int(reach[std::size_t(i + g.n[0] * (j + g.n[1] * k))]) == nearestBruteForce(g, i, j, k, nonEmpty));
        }
  }
}

TEST_CASE("the leap reach is the distance to the nearest cell of another kind", "[engine][skip]") {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 30; ++trial) {
    const CellGrid g = gridOf(7 + trial % 5, 5 + trial % 3, 6, 8);
    auto empty = randomEmptiness(g, rng, trial % 2 ? 0.01 : 0.0);
    if (trial >= 20) {  // three kinds: empty, visible, and visible with another field (a slab of it)
      const std::int64_t from = trial % 3, to = from + 2 + trial % 2;
      for (std::int64_t k = 0; k < g.n[2]; ++k)
        for (std::int64_t j = 0; j < g.n[1]; ++j)
          for (std::int64_t i = from; i < std::min(to, g.n[0]); ++i)
            if (!empty[std::size_t(i + g.n[0] * (j + g.n[1] * k))]) empty[std::size_t(i + g.n[0] * (j + g.n[1] * k))] = 2;
    }
    const auto reach = leapReach(g, empty);
    for (std::int64_t k = 0; k < g.n[2]; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j)
        for (std::int64_t i = 0; i < g.n[0]; ++i) {
          const std::size_t at = std::size_t(i + g.n[0] * (j + g.n[1] * k));
          const auto otherKind = [&](std::int64_t c) { return empty[std::size_t(c)] != empty[at]; };
          REQUIRE(int(reach[at]) == nearestBruteForce(g, i, j, k, otherKind));
        }
  }
}

TEST_CASE("leaping through both kinds of cell takes the same samples in cells that are not empty", "[engine][skip]") {
  // As below, with the reach of both kinds: the runs in non-empty cells may now span several
  // cells, but the samples they cover, in order, are those the cell-by-cell walk gives them.
  std::mt19937 rng(14);
  int spanned = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int size = trial % 3 == 0 ? 4 : 8;
    const CellGrid g = gridOf(12, 9, 10, size);
    auto empty = randomEmptiness(g, rng, trial % 4 == 0 ? 0.02 : 0.0);
    if (trial % 2)  // mostly non-empty, with empty blobs and scattered empty cells
      for (auto& e : empty) e = !e;
    const auto reach = leapReach(g, empty);
    const TestRay ray = randomRay(rng, trial, size);
    const Vec3f o = ray.o, d = ray.d;
    const std::int64_t n = TestRay::kSamples;
    auto firstAtOrAfter = [&](float t) { return ray.firstAtOrAfter(t); };
    auto taken = [&](const std::uint8_t* r, int& runs) {
      std::vector<std::int64_t> samples;
      std::int64_t covered = 0;
      runs = 0;
      forEachCellRun(&g, o, d, 0.f, n, firstAtOrAfter, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
        REQUIRE(b == covered);
        covered = e;
        if (e > b && !empty[std::size_t(cell)]) {
          ++runs;
          for (std::int64_t k = b; k < e; ++k) samples.push_back(k);
        }
        return true;
      }, r);
      REQUIRE(covered == n);
      return samples;
    };
    int plainRuns = 0, leapingRuns = 0;
    const auto plain = taken(nullptr, plainRuns), leaping = taken(reach.data(), leapingRuns);
    INFO("trial " << trial);
    REQUIRE(plain == leaping);
    spanned += leapingRuns < plainRuns;
  }
  CHECK(spanned > 1000);  // most rays take several non-empty cells in one run
}

TEST_CASE("space leaping visits the same runs in cells that are not empty", "[engine][skip]") {
  // Rays from random points in random directions (axis-aligned and diagonal ones included, where
  // face crossings tie), through grids with blobs and scattered cells: the runs in non-empty
  // cells, samples and cells, are those of the walk that visits every cell; every sample is in
  // one run.
  std::mt19937 rng(12);
  int leapt = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int size = trial % 3 == 0 ? 4 : 8;
    const CellGrid g = gridOf(12, 9, 10, size);
    const auto empty = randomEmptiness(g, rng, trial % 4 == 0 ? 0.02 : 0.0);
    const auto reach = chessboardReach(g, empty);
    const TestRay ray = randomRay(rng, trial, size);
    const Vec3f o = ray.o, d = ray.d;
    const std::int64_t n = TestRay::kSamples;
    auto firstAtOrAfter = [&](float t) { return ray.firstAtOrAfter(t); };
    using Run = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
    auto walk = [&](const std::uint8_t* r) {
      std::vector<Run> full;
      std::int64_t covered = 0;
      forEachCellRun(&g, o, d, 0.f, n, firstAtOrAfter, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
        REQUIRE(b == covered);
        covered = e;
        if (e > b && !empty[std::size_t(cell)]) full.emplace_back(b, e, cell);
        return true;
      }, r);
      REQUIRE(covered == n);
      return full;
    };
    const auto plain = walk(nullptr), leaping = walk(reach.data());
    INFO("trial " << trial);
    REQUIRE(plain == leaping);
    leapt += reach[std::size_t(g.cellAt(o.x, o.y, o.z))] > 1;
  }
  CHECK(leapt > 1000);  // most rays start with a leap
}

TEST_CASE("the empty cells kept with a volume are those of the table, whatever its step", "[engine][skip]") {
  const Volume v = makeSheppLogan(32);
  const ValueRange range = v.range();
  const double mid = 0.5 * (range.lo + range.hi);
  const TransferFunction upper({{range.lo, {1, 1, 1}}, {range.hi, {1, 1, 1}}}, {{range.lo, 0}, {mid, 0}, {range.hi, 0.5}});
  const TransferFunction all({{range.lo, {1, 1, 1}}, {range.hi, {1, 1, 1}}}, {{range.lo, 0.1}, {range.hi, 0.5}});
  const TfTable coarse(upper, range, 1.0), fine(upper, range, 0.125), everywhere(all, range, 1.0);
  const auto a = emptyCellsOf(v, 4, coarse, false);
  // The same transparency at another step: the same cells, built once.
  CHECK(emptyCellsOf(v, 4, fine, false) == a);
  // Each is what classifying afresh gives, cell by cell and in its leap reach.
  const Macrocells& cells = *VolumeCache::macrocells(v, 4);
  for (const auto& [table, kept] : {std::pair{&coarse, a}, std::pair{&everywhere, emptyCellsOf(v, 4, everywhere, false)}}) {
    const EmptyCells fresh(cells, *table, false);
    std::int64_t emptyCount = 0;
    for (std::int64_t c = 0; c < cells.cellCount(); ++c) {
      REQUIRE(kept->empty(c) == fresh.empty(c));
      REQUIRE(kept->reach()[c] == fresh.reach()[c]);
      emptyCount += fresh.empty(c);
    }
    // Half the values transparent leaves some cells empty; a function opaque everywhere, none.
    CHECK((table == &coarse ? emptyCount > 0 : emptyCount == 0));
  }
  CHECK(emptyCellsOf(v, 4, everywhere, false) != a);
  // Without a leap reach, or pre-integrated: kept apart.
  CHECK(emptyCellsOf(v, 4, coarse, false, EmptyCells::Reach::None) != a);
  CHECK(emptyCellsOf(v, 4, coarse, true) != a);
}
