// Numerical stability: extreme steps, opacities, values, grids and cameras. Every image must stay
// finite and in [0, 1]; where a closed form exists the render must still meet it.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "../error_text.hpp"
#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

void requireFiniteUnit(const Image& img) {
  for (float c : img.rgba) {
    REQUIRE(std::isfinite(c));
    REQUIRE(c >= 0.f);
    REQUIRE(c <= 1.f);
  }
}

std::vector<BlendMode> allModes() {
  return {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average, BlendMode::Xray, BlendMode::Iso};
}

}  // namespace

TEST_CASE("tiny steps stay bounded and meet the closed form and the reference", "[stability]") {
  // 10^5 samples per ray through the 32 mm slab: still the closed form.
  Volume slab = makeBox({4, 4, 64}, {1, 1, 0.5}, 1.0);
  RenderSettings s;
  s.shade = false;
  s.ertAlpha = 1;
  s.stepMm = 32.0 / 1e5;
  RenderStats stats;
  Image img = render(slab, constantTf({1, 1, 1}, 0.05), orthoAlongZ(2), s, {1, 1}, &stats);
  CHECK(stats.samples >= 100000);
  CHECK(img.pixel(0, 0)[3] == Approx(1 - std::pow(0.95, 32)).epsilon(5e-4));
  // Fine steps agree with the double-precision reference on a smooth field.
  Volume ramp = makeRamp({8, 8, 64}, {1, 1, 1}, {0, 0, 1}, 0);
  TransferFunction tf({{0, {1, 0.5, 0.25}}, {63, {0.2, 0.4, 1}}}, {{0, 0.0}, {63, 0.3}});
  const float reference = renderReference(ramp, tf, orthoAlongZ(2), s, {1, 1}).pixel(0, 0)[0];
  for (double step : {0.5, 0.25, 0.125}) {
    s.stepMm = step;
    INFO("step " << step);
    CHECK(render(ramp, tf, orthoAlongZ(2), s, {1, 1}).pixel(0, 0)[0] == Approx(reference).margin(5e-6));
  }
  // Below the voxel spacing the error falls at (at least) second order, the midpoint rule's,
  // until float round-off (a few 1e-6) takes over. Above the spacing, on this exactly linear
  // field, it levels off near 1.4e-4.
  auto errorAt = [&](double step) {
    s.stepMm = step;
    return std::abs(render(ramp, tf, orthoAlongZ(2), s, {1, 1}).pixel(0, 0)[0] - reference);
  };
  const double coarse = errorAt(0.8), half = errorAt(0.4);
  INFO("error at 0.8 mm " << coarse << ", at 0.4 mm " << half);
  CHECK(half < coarse / 3.5);
  CHECK(errorAt(0.2) < 1e-5);
}

TEST_CASE("opacity near 0 and near 1 everywhere, and steep ramps", "[stability]") {
  Volume v = makeSheppLogan(32);
  Camera cam = Camera::orbit(v.grid(), 20, 10, 1.2);
  for (double alpha : {0.0, 1e-9, 1e-4, 0.5, 1 - 1e-9, 1.0}) {
    TransferFunction tf({{v.range().lo, {1, 1, 1}}}, {{v.range().lo, alpha}});
    for (double step : {0.01, 1.0, 50.0}) {
      for (bool preint : {false, true}) {
        RenderSettings s;
        s.stepMm = step;
        s.preIntegrate = preint;
        Image img = render(v, tf, cam, s, {16, 16});
        INFO("alpha " << alpha << " step " << step << " preint " << preint);
        requireFiniteUnit(img);
        if (alpha == 0.0) CHECK(img.pixel(8, 8)[3] == 0.f);
        if (alpha == 1.0) CHECK(img.pixel(8, 8)[3] == 1.f);
      }
    }
  }
  // A step from transparent to opaque within one HU.
  TransferFunction steep({{0, {1, 0, 0}}, {1, {0, 1, 0}}}, {{0, 0}, {1, 1}});
  requireFiniteUnit(render(v, steep, cam, RenderSettings{}, {16, 16}));
}

TEST_CASE("float volumes with NaN, infinities and extreme values render defined images", "[stability]") {
  Volume v = makeBox({12, 12, 12}, {1, 1, 1}, 100.0);
  v.setValue(5, 5, 5, NAN);
  v.setValue(6, 5, 5, INFINITY);
  v.setValue(5, 6, 5, -INFINITY);
  v.setValue(2, 2, 2, 3e38);
  v.setValue(9, 9, 9, -3e38);
  v.updateRange();
  CHECK(std::isfinite(v.range().lo));
  CHECK(std::isfinite(v.range().hi));
  Camera cam = Camera::orbit(v.grid(), 10, 10, 1);
  for (BlendMode mode : allModes())
    for (bool skip : {true, false})
      for (bool preint : {false, true}) {
        RenderSettings s;
        s.mode = mode;
        s.isoValue = 50;
        s.skipEmptySpace = skip;
        s.preIntegrate = preint;
        TransferFunction tf = presetTransferFunction("grayscale", v.range());
        INFO("mode " << toString(mode) << " skip " << skip << " preint " << preint);
        const Image img = render(v, tf, cam, s, {24, 24});
        requireFiniteUnit(img);
        for (float x : img.value) REQUIRE(!std::isnan(x));
        if (skip && !preint) {  // once per mode: the reference defines the same behaviour
          const Image ref = renderReference(v, tf, cam, s, {24, 24});
          requireFiniteUnit(ref);
          for (float x : ref.value) REQUIRE(!std::isnan(x));
        }
      }
  // The average leaves NaN out: a column of 100 with one NaN voxel still averages 100.
  Volume holes = makeBox({4, 4, 8}, {1, 1, 1}, 100.0);
  for (std::int64_t k = 0; k < 8; ++k) holes.setValue(1, 1, k, k == 3 ? NAN : 100.0);
  holes.updateRange();
  RenderSettings avg;
  avg.mode = BlendMode::Average;
  avg.skipEmptySpace = false;
  const Image mean = render(holes, TransferFunction(), orthoAlongZ(4), avg, {4, 4});
  for (float x : mean.value) CHECK(x == Approx(100).epsilon(1e-6));
  // A column of NaN only is drawn as a miss: the background.
  for (std::int64_t k = 0; k < 8; ++k)
    for (std::int64_t j = 0; j < 4; ++j)
      for (std::int64_t i = 0; i < 4; ++i) holes.setValue(i, j, k, NAN);
  holes.updateRange();
  avg.background = {0.25, 0.5, 0.75};
  const Image none = render(holes, TransferFunction(), orthoAlongZ(4), avg, {4, 4});
  CHECK(none.pixel(1, 1)[0] == 0.25f);
  CHECK(none.pixel(1, 1)[3] == 0.f);
  // In composite mode NaN is empty even where the transfer function is opaque at every value,
  // with and without pre-integration, in the fast path and the reference alike.
  const TransferFunction opaque({{0, {1, 1, 1}}}, {{0, 0.9}});
  RenderSettings comp;
  comp.shade = false;
  comp.background = {0.25, 0.5, 0.75};
  for (bool preint : {false, true}) {
    comp.preIntegrate = preint;
    INFO("preint " << preint);
    const Image fast = render(holes, opaque, orthoAlongZ(4), comp, {4, 4});
    CHECK(fast.pixel(1, 1)[2] == 0.75f);
    CHECK(fast.pixel(1, 1)[3] == 0.f);
  }
  CHECK(renderReference(holes, opaque, orthoAlongZ(4), comp, {4, 4}).pixel(1, 1)[3] == 0.f);
}

TEST_CASE("16-bit full range and anisotropic spacing up to 1:100", "[stability]") {
  Volume u16 = makeRamp({16, 16, 16}, {1, 1, 1}, {4096, 0, 0}, 0);
  Volume full(u16.grid(), VoxelType::U16);
  for (std::int64_t k = 0; k < 16; ++k)
    for (std::int64_t j = 0; j < 16; ++j)
      for (std::int64_t i = 0; i < 16; ++i) full.setValue(i, j, k, std::min(65535.0, u16.value(i, j, k) + double(j) * 300));
  full.updateRange();
  CHECK(full.range().hi == 65535);
  for (BlendMode mode : allModes()) {
    RenderSettings s;
    s.mode = mode;
    s.isoValue = 30000;
    requireFiniteUnit(render(full, presetTransferFunction("grayscale", full.range()),
                             Camera::orbit(full.grid(), 30, 30, 1), s, {16, 16}));
  }
  for (Vec3 spacing : {Vec3{1, 1, 100}, Vec3{100, 1, 1}, Vec3{0.01, 1, 1}}) {
    Volume slab = makeBox({6, 6, 6}, spacing, 1.0);
    RenderSettings s;
    s.mode = BlendMode::Xray;
    s.muZeroValue = 0;
    s.muPerMm = 0.001;
    Camera cam = Camera::lookAtCamera({0, 0, -1e4}, {0, 0, 0}, {0, 1, 0}, Projection::Orthographic);
    cam.orthoHeightMm = 1e-3;  // a single central ray along z
    Image img = render(slab, TransferFunction(), cam, s, {1, 1});
    INFO("spacing " << spacing.x << "," << spacing.y << "," << spacing.z);
    CHECK(img.valueAt(0, 0) == Approx(std::exp(-0.001 * 6 * spacing.z)).epsilon(1e-5));
  }
}

TEST_CASE("1x1x1 and 2x2x2 volumes", "[stability]") {
  for (std::int64_t n : {1, 2}) {
    Volume v = makeBox({n, n, n}, {1, 1, 1}, 1.0);
    for (BlendMode mode : allModes()) {
      RenderSettings s;
      s.mode = mode;
      s.isoValue = 0.5;
      s.muZeroValue = 0;
      Image img = render(v, constantTf({1, 1, 1}, 0.5), Camera::orbit(v.grid(), 15, 15, 1), s, {9, 9});
      requireFiniteUnit(img);
      CHECK(img.pixel(4, 4)[3] > 0.f);  // the centre ray meets the volume
    }
  }
}

TEST_CASE("cameras inside, on a face, grazing, along axes, through corners, extreme fields of view",
          "[stability]") {
  Volume v = makeSheppLogan(32);
  TransferFunction tf = presetTransferFunction("ct-skin", v.range(), guessHuOffset(v));
  const Vec3 c = v.grid().centreMm();
  const double half = 100;  // the phantom spans ±100 mm
  std::vector<Camera> cams = {
      Camera::lookAtCamera(c, c + Vec3{0, 1, 0}, {0, 0, 1}),                        // inside, at the centre
      Camera::lookAtCamera(c + Vec3{0, -half, 0}, c, {0, 0, 1}),                   // on a face
      Camera::lookAtCamera(c + Vec3{-300, -half, 0}, c + Vec3{0, -half, 0}, {0, 0, 1}),  // grazing the face
      Camera::lookAtCamera(c + Vec3{0, 0, -400}, c, {0, 1, 0}, Projection::Orthographic),  // along z
      Camera::lookAtCamera(c + Vec3{-300, -300, -300}, c + Vec3{-half, -half, -half}, {0, 0, 1}),  // at a corner
      Camera::lookAtCamera(c + Vec3{0, -400, 0}, c, {0, 0, 1}, Projection::Perspective, 0.01),
      Camera::lookAtCamera(c + Vec3{0, -400, 0}, c, {0, 0, 1}, Projection::Perspective, 179.0),
      Camera::lookAtCamera(c + Vec3{0, -400, 0}, c, {1e-7, 1e-7, 1}),  // up vector almost the view's normal
      Camera::lookAtCamera(c + Vec3{0, -400, 0}, c, {0, 1, 1e-6}),      // up almost along the view
  };
  for (std::size_t i = 0; i < cams.size(); ++i)
    for (BlendMode mode : allModes()) {
      RenderSettings s;
      s.mode = mode;
      s.isoValue = 0;
      INFO("camera " << i << " mode " << toString(mode));
      requireFiniteUnit(render(v, tf, cams[i], s, {17, 13}));
    }
}

TEST_CASE("a camera 10^7 voxels away still samples where it should", "[stability]") {
  // A 32 µm ramp seen from 10 m: the ray parameter at the volume is 10^7 voxels, where a float
  // resolves only a whole voxel. An opacity band 1.5 voxels thick must still absorb what it should.
  Volume ramp = makeRamp({8, 8, 32}, {0.001, 0.001, 0.001}, {0, 0, 1}, 0);
  const Vec3 c = ramp.grid().centreMm();
  const double sigma = 100;  // per mm, over values 15.3 .. 16.8: 1.5 voxels, 1.5 µm
  const double a = -std::expm1(-sigma * 0.001);  // per voxel
  TransferFunction tf({{0, {1, 1, 1}}}, {{15.29, 0}, {15.3, a}, {16.8, a}, {16.81, 0}}, 0.001);
  const double expected = -std::expm1(-sigma * 0.0015);
  RenderSettings s;
  s.shade = false;
  s.ertAlpha = 1;
  s.stepMm = 0.0001;
  for (Projection projection : {Projection::Orthographic, Projection::Perspective}) {
    Camera far = Camera::lookAtCamera(c + Vec3{0, 0, -1e4}, c, {0, 1, 0}, projection, 1e-6);
    far.orthoHeightMm = 0.004;
    INFO((projection == Projection::Orthographic ? "ortho" : "perspective"));
    s.skipEmptySpace = true;
    Image on = render(ramp, tf, far, s, {3, 3});
    CHECK(on.pixel(1, 1)[3] == Approx(expected).epsilon(0.03));  // ± the band's 0.01-wide edges
    s.skipEmptySpace = false;
    CHECK(bitEqual(on, render(ramp, tf, far, s, {3, 3})));
  }
}

TEST_CASE("very large dims are rejected clearly, not allocated", "[stability]") {
  Grid g;
  g.dims = {1 << 20, 1 << 20, 1 << 20};  // 4 EiB: the allocator must not be asked
  CHECK_THAT(errorOf([&] { Volume(g, VoxelType::F32); }),
             Catch::Contains("1048576×1048576×1048576 f32 voxels is larger than the 128 TiB address space"));
  g.dims = {1 << 21, 1 << 21, 1 << 21};  // 2^63 voxels overflow int64; as f32 bytes they wrap to 0
  CHECK_THROWS_AS(Volume(g, VoxelType::F32), std::invalid_argument);
}
