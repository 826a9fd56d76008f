// Empty-space skipping: space leaping visits exactly the runs of the cell-by-cell walk, and the
// cells it leaves out, macrocells and voxel cells, hold only samples of opacity 0.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "render/cell_walk.hpp"
#include "render/sampler.hpp"
#include "setup/empty_cells.hpp"
#include "setup/frame_setup.hpp"
#include "setup/voxel_cells.hpp"
#include "tilecast/phantom.hpp"
#include "tilecast/simd.hpp"
#include "tilecast/tilecast.hpp"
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

namespace {

// Points in cell (i, j, k) of the voxels as the sampler places them: its corners, the middles of
// its faces and random interior points, and the same a float step either side of its faces.
std::vector<Vec3f> pointsOfCell(std::int64_t i, std::int64_t j, std::int64_t k, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<Vec3f> out;
  const float fx[] = {0.f, 0.5f, 1.f, u(rng), u(rng)};
  for (float a : fx)
    for (float b : fx)
      for (float c : {0.f, 1.f, u(rng)}) {
        const Vec3f p{float(i) + a, float(j) + b, float(k) + c};
        out.push_back(p);
        out.push_back({std::nextafter(p.x, -1.f), std::nextafter(p.y, 1e9f), std::nextafter(p.z, -1.f)});
      }
  return out;
}

// Every sample of every cell the voxel cells leave out has opacity 0 under the table, as the
// scalar sampler computes it; returns the counts of cells left out and kept.
template <class T> std::pair<std::int64_t, std::int64_t> checkVoxelCells(const Volume& v, const TfTable& table) {
  const VoxelCells cells(v, table);
  const Sampler<T> sampler(v);
  const CellLocator locate(v.grid().dims);
  std::mt19937 rng(11);
  std::pair<std::int64_t, std::int64_t> counts{0, 0};
  const auto& d = v.grid().dims;
  for (std::int64_t k = 0; k < std::max<std::int64_t>(d[2] - 1, 1); ++k)
    for (std::int64_t j = 0; j < std::max<std::int64_t>(d[1] - 1, 1); ++j)
      for (std::int64_t i = 0; i < std::max<std::int64_t>(d[0] - 1, 1); ++i) {
        const bool kept = cells.visible(i, j, k);
        (kept ? counts.second : counts.first) += 1;
        for (const Vec3f& p : pointsOfCell(i, j, k, rng)) {
          const CellLocator::Cell c = locate.locate(p.x, p.y, p.z);
          if (cells.visible(c.i, c.j, c.k)) continue;
          const float value = sampler.sample(p.x, p.y, p.z);
          INFO("cell " << c.i << " " << c.j << " " << c.k << " value " << value);
          REQUIRE(table.lookup(value).alpha == 0.f);
        }
      }
  return counts;
}

}  // namespace

TEST_CASE("a voxel cell left out holds only samples of opacity 0", "[engine][skip]") {
  const Volume head = makeSheppLogan(24);
  const ValueRange range = head.range();
  const double lo = range.lo, hi = range.hi, w = hi - lo;
  const Vec3 white{1, 1, 1};
  // A steep ramp; a band visible only between two transparent ranges (a cell whose corners lie on
  // both sides of it is visible in between); opaque everywhere.
  const TransferFunction ramp({{lo, white}, {hi, white}}, {{lo, 0}, {lo + 0.55 * w, 0}, {lo + 0.57 * w, 0.9}, {hi, 0.9}});
  const TransferFunction band({{lo, white}, {hi, white}},
                              {{lo, 0}, {lo + 0.3 * w, 0}, {lo + 0.31 * w, 0.8}, {lo + 0.32 * w, 0}, {hi, 0}});
  const TransferFunction opaque({{lo, white}, {hi, white}}, {{lo, 0.2}, {hi, 0.5}});
  // The phantom as floats with NaN and infinities, and in one-voxel-wide slabs.
  Volume holes(head.grid(), VoxelType::F32);
  for (std::int64_t k = 0; k < 24; ++k)
    for (std::int64_t j = 0; j < 24; ++j)
      for (std::int64_t i = 0; i < 24; ++i) {
        const int at = int(i * 7 + j * 3 + k) % 211;
        holes.setValue(i, j, k, at == 0 ? NAN : at == 1 ? INFINITY : at == 2 ? -INFINITY : head.value(i, j, k));
      }
  holes.updateRange();
  Grid slab = head.grid();
  slab.dims = {1, 24, 24};
  Volume thin(slab, head.type());
  for (std::int64_t k = 0; k < 24; ++k)
    for (std::int64_t j = 0; j < 24; ++j) thin.setValue(0, j, k, head.value(12, j, k));
  thin.updateRange();
  for (const auto& [name, tf] : {std::pair{"ramp", &ramp}, std::pair{"band", &band}, std::pair{"opaque", &opaque}}) {
    const TfTable table(*tf, range, 0.7);
    INFO(name);
    for (const Volume* v : {&head, static_cast<const Volume*>(&holes), static_cast<const Volume*>(&thin)}) {
      const auto [out, kept] = v == &holes ? checkVoxelCells<float>(*v, table) : checkVoxelCells<std::int16_t>(*v, table);
      // Each function leaves out some cells and keeps others, but the opaque one, which keeps all.
      CHECK(kept > 0);
      CHECK((tf == &opaque ? out == 0 : out > 0));
    }
  }
}

TEST_CASE("a frame tests voxel cells where they leave out more than its macrocells, and renders the same", "[engine][skip]") {
  const Volume v = makeSheppLogan(48);
  const Camera camera = Camera::orbit(v.grid(), 35, 25, 1.3);
  const TransferFunction bone = presetTransferFunction("ct-bone", v.range(), guessHuOffset(v));
  const Scene scene = Scene::single(std::make_shared<const Volume>(v), bone);
  auto frame = [&](const Scene& sc, bool preIntegrate, VoxelCellsWhen when) {
    RenderSettings s;
    s.preIntegrate = preIntegrate;
    s.stepMm = 0.5;
    return makeFrameSetup(sc, camera, resolveSettings(s, sc, {32, 32}), {32, 32}, when);  // as runFrame does
  };
  // Probes never build them; the first frame with a transfer function goes without, the second
  // builds them (bone: the phantom's skull leaves most voxels of its macrocells transparent).
  CHECK_FALSE(frame(scene, false, VoxelCellsWhen::IfKept).voxelCells);
  CHECK_FALSE(frame(scene, false, VoxelCellsWhen::SecondAsk).voxelCells);
  const FrameSetup second = frame(scene, false, VoxelCellsWhen::SecondAsk);
  REQUIRE(second.voxelCells);
  CHECK(second.voxelCells->emptyFraction() > 0.5);
  CHECK(frame(scene, false, VoxelCellsWhen::IfKept).voxelCells == second.voxelCells);
  // Kept with the volume, whatever the step: the same cells for another.
  const TfTable other(bone, v.range(), 0.25);
  CHECK(voxelCellsOf(*scene.primary().volume, other, VoxelCellsWhen::IfKept) == second.voxelCells);
  // Pre-integration reads segments across cells, so it never tests them; a function opaque
  // everywhere leaves nothing out.
  CHECK_FALSE(frame(scene, true, VoxelCellsWhen::Now).voxelCells);
  const Vec3 white{1, 1, 1};
  const Scene opaque = Scene::single(
      scene.primary().volume, TransferFunction({{v.range().lo, white}}, {{v.range().lo, 0.01}, {v.range().hi, 0.2}}));
  CHECK_FALSE(frame(opaque, false, VoxelCellsWhen::Now).voxelCells);
  // With the cells kept, frames render as without skipping, bit for bit, on the SIMD kernels,
  // the scalar code and the blocked layout (which samples without kernels).
  Engine engine(scene, EngineOptions{2});
  auto image = [&](VoxelLayout layout, bool shade, bool skip) {
    FrameRequest r;
    r.scene = scene;
    r.camera = camera;
    r.settings.shade = shade;
    r.settings.stepMm = 0.5;
    r.settings.skipEmptySpace = skip;
    r.size = {41, 33};
    r.layout = layout;
    auto sink = std::make_shared<ImageAssembler>(r.size, r.refinement);
    engine.render(r, sink).wait();
    return sink->image();
  };
  const std::string target = simdTarget();
  for (const std::string& t : {target, std::string("scalar")})
    for (VoxelLayout layout : {VoxelLayout::Linear, VoxelLayout::Blocked})
      for (bool shade : {true, false}) {
        setSimdTarget(t);
        INFO("target " << t << " layout " << int(layout) << " shade " << shade);
        CHECK(image(layout, shade, true).rgba == image(layout, shade, false).rgba);
      }
  setSimdTarget(target);
}

TEST_CASE("the volume's derived objects stay within their byte budget", "[engine][skip]") {
  const Volume v = makeSheppLogan(8);
  const std::size_t half = VolumeCache::kDerivedBytes / 2;
  VolumeCache::keep(v, "a", std::make_shared<int>(1), half);
  VolumeCache::keep(v, "b", std::make_shared<int>(2), half);
  CHECK(VolumeCache::derived(v, "a"));  // a is the most recent now
  VolumeCache::keep(v, "c", std::make_shared<int>(3), half);
  // a and c fit; b, the least recently asked for, went.
  CHECK(VolumeCache::derived(v, "a"));
  CHECK_FALSE(VolumeCache::derived(v, "b"));
  CHECK(*std::static_pointer_cast<const int>(VolumeCache::derived(v, "c")) == 3);
  // Small objects count against the number kept only.
  for (int i = 0; i < int(VolumeCache::kDerivedEntries) - 2; ++i) VolumeCache::keep(v, std::to_string(i), std::make_shared<int>(i));
  CHECK(VolumeCache::derived(v, "a"));
  CHECK(VolumeCache::derived(v, "c"));
}
