// Renders checked against closed-form answers.
#include <catch2/catch.hpp>

#include <cmath>

#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

TEST_CASE("X-ray through a homogeneous slab is exp(-mu L)", "[engine][render][analytic]") {
  // 8 × 8 × 64 voxels of 1 × 1 × 0.5 mm: every ray along z crosses L = 32 mm.
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  RenderSettings s;
  s.mode = BlendMode::Xray;
  s.muPerMm = 0.05;
  s.muZeroValue = 0;
  const double expected = std::exp(-0.05 * 32);
  for (double step : {0.1, 0.25, 0.37, 1.3, 5.0, 40.0}) {
    s.stepMm = step;
    Image img = render(slab, TransferFunction(), orthoAlongZ(6), s, {7, 5});
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 7; ++x) {
        INFO("step " << step << " pixel " << x << "," << y);
        REQUIRE(std::abs(img.valueAt(x, y) - expected) / expected < 1e-5);
        REQUIRE(img.pixel(x, y)[0] == Approx(1 - expected).epsilon(1e-5));
      }
  }
}

TEST_CASE("X-ray along oblique parallel rays integrates the chord length", "[engine][render][analytic]") {
  Volume box = makeBox({20, 16, 12}, {1, 1.5, 2}, 1.0);  // 20 × 24 × 24 mm, centred at 0
  RenderSettings s;
  s.mode = BlendMode::Xray;
  s.muPerMm = 0.03;
  s.muZeroValue = 0;
  const Vec3 eye{150, 80, -120};
  Camera cam = Camera::lookAtCamera(eye, {0, 0, 0}, {0, 0, 1}, Projection::Orthographic);
  cam.orthoHeightMm = 40;
  const int w = 21, h = 17;
  Image img = render(box, TransferFunction(), cam, s, {w, h});
  // The camera model, derived independently: forward, right = forward × up, up' = right × forward.
  Vec3 f = normalize(Vec3{0, 0, 0} - eye), r = normalize(cross(f, {0, 0, 1})), u = cross(r, f);
  const Vec3 lo{-10, -12, -12}, hi{10, 12, 12};
  int hits = 0;
  for (int py = 0; py < h; ++py)
    for (int px = 0; px < w; ++px) {
      double su = (2.0 * (px + 0.5) / w - 1) * 20.0 * w / h, sv = (1 - 2.0 * (py + 0.5) / h) * 20.0;
      Vec3 o = eye + r * su + u * sv;
      double t0 = -1e30, t1 = 1e30;
      for (int a = 0; a < 3; ++a) {
        double ta = (lo[a] - o[a]) / f[a], tb = (hi[a] - o[a]) / f[a];
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      }
      double len = std::max(0.0, t1 - t0);
      if (len > 0) ++hits;
      double expected = std::exp(-0.03 * len);
      INFO("pixel " << px << "," << py << " chord " << len);
      REQUIRE(img.valueAt(px, py) == Approx(expected).epsilon(1e-5));
    }
  CHECK(hits > w * h / 4);
}

TEST_CASE("composite through an emission-absorption slab is c(1 - exp(-sigma L))", "[engine][render][analytic]") {
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  const Vec3 c{0.8, 0.4, 0.2}, bg{0.1, 0.2, 0.3};
  TransferFunction tf = constantTf(c, 0.05);  // 5% per mm
  const double sigma = -std::log(0.95), tr = std::exp(-sigma * 32);
  RenderSettings s;
  s.shade = false;
  s.ertAlpha = 1;
  s.background = bg;
  for (bool preint : {false, true})
  for (double step : {0.1, 0.37, 0.5, 1.3, 5.0}) {
    s.stepMm = step;
    s.preIntegrate = preint;
    Image img = render(slab, tf, orthoAlongZ(6), s, {5, 5});
    for (int i = 0; i < 25; ++i) {
      INFO("step " << step << " preint " << preint);
      REQUIRE(img.rgba[i * 4 + 0] == Approx(c.x * (1 - tr) + bg.x * tr).margin(2e-5));
      REQUIRE(img.rgba[i * 4 + 1] == Approx(c.y * (1 - tr) + bg.y * tr).margin(2e-5));
      REQUIRE(img.rgba[i * 4 + 2] == Approx(c.z * (1 - tr) + bg.z * tr).margin(2e-5));
      REQUIRE(img.rgba[i * 4 + 3] == Approx(1 - tr).margin(2e-5));
    }
  }
}

TEST_CASE("pre-integration integrates a thin opacity peak on a ramp exactly at any step", "[engine][render][analytic]") {
  // v = z index along the ray, one unit per mm; the opacity is a triangle 0.8 units wide, so
  // D = ∫σ(v(t)) dt = ∫σ(v) dv and the white pixel's opacity is 1 − exp(−D).
  Volume ramp = makeRamp({8, 8, 64}, {1, 1, 1}, {0, 0, 1}, 0);
  TransferFunction tf({{0, {1, 1, 1}}}, {{0, 0}, {29.9, 0}, {30.3, 0.5}, {30.7, 0}, {63, 0}});
  double depth = 0;  // Simpson's rule over the peak
  const int n = 20000;
  for (int i = 0; i <= n; ++i) {
    const double w = i == 0 || i == n ? 1 : i % 2 ? 4 : 2;
    depth += w * tf.sigmaPerMm(29.9 + 0.8 * i / n);
  }
  depth *= 0.8 / n / 3;
  const double expected = -std::expm1(-depth);
  REQUIRE(expected > 0.2);
  RenderSettings s;
  s.shade = false;
  s.ertAlpha = 1;
  for (double step : {0.3, 1.0, 2.5, 4.0, 7.0}) {
    s.stepMm = step;
    s.preIntegrate = true;
    INFO("step " << step);
    CHECK(render(ramp, tf, orthoAlongZ(2), s, {1, 1}).pixel(0, 0)[3] == Approx(expected).margin(1e-3));
  }
  // Midpoint samples 4 mm apart at v = …, 29.5, 33.5, … never see the peak.
  s.stepMm = 4;
  s.preIntegrate = false;
  CHECK(render(ramp, tf, orthoAlongZ(2), s, {1, 1}).pixel(0, 0)[3] < 0.01f);
}

TEST_CASE("early ray termination stops at the threshold and saves samples", "[engine][render][analytic]") {
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  TransferFunction tf = constantTf({1, 1, 1}, 0.5);
  RenderSettings s;
  s.shade = false;
  s.qualityDb = 0;  // the fixed default step: a homogeneous slab would let the quality control take huge ones
  RenderStats withErt, without;
  s.ertAlpha = 0.99;
  Image a = render(slab, tf, orthoAlongZ(6), s, {4, 4}, &withErt);
  s.ertAlpha = 1;
  Image b = render(slab, tf, orthoAlongZ(6), s, {4, 4}, &without);
  CHECK(withErt.samples < without.samples / 4);
  for (int i = 0; i < 16; ++i) {
    CHECK(a.rgba[i * 4 + 3] >= 0.99f);
    CHECK(std::abs(a.rgba[i * 4] - b.rgba[i * 4]) <= 0.01f);
  }
}

TEST_CASE("a ray ended early takes the rest of its transmission as its last colour", "[engine][render][analytic]") {
  // 32 mm of opacity 0.5 a millimetre: what a ray leaves at the back is 0.5^32, so the image
  // without termination is the slab's colour; ended at transmission 0.1, it must be the same, not
  // 0.9 of it.
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  TransferFunction tf = constantTf({0.8, 0.5, 0.2}, 0.5);
  RenderSettings s;
  s.shade = false;
  s.qualityDb = 0;
  RenderStats ended, whole;
  s.ertAlpha = 0.9;
  const Image a = render(slab, tf, orthoAlongZ(6), s, {4, 4}, &ended);
  s.ertAlpha = 1;
  const Image b = render(slab, tf, orthoAlongZ(6), s, {4, 4}, &whole);
  CHECK(ended.samples < whole.samples / 4);
  for (int i = 0; i < 16; ++i) {
    CHECK(a.rgba[i * 4 + 3] == 1.f);
    for (int c = 0; c < 3; ++c) {
      CHECK(a.rgba[i * 4 + c] == Approx(b.rgba[i * 4 + c]).margin(1e-5));
      CHECK(a.rgba[i * 4 + c] <= a.rgba[i * 4 + 3]);
    }
  }
}

TEST_CASE("MIP of a sphere: the sphere value inside the silhouette, the background outside", "[engine][render][analytic]") {
  const int n = 48;
  Volume ball = makeSphere(n, 0.6, 1000, 100);  // radius 14.4 voxels of 1 mm, centred at 0
  const double radius = 0.6 * n / 2;
  RenderSettings s;
  s.mode = BlendMode::Mip;
  s.background = {0.25, 0.5, 0.75};
  const double height = 64;
  const int size = 65;
  Image img = render(ball, TransferFunction(), orthoAlongZ(height), s, {size, size});
  int inside = 0, outside = 0, beyond = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      Vec3 p = orthoPixelPoint(px, py, size, size, height);
      double rho = std::hypot(p.x, p.y);
      INFO("pixel " << px << "," << py << " at " << p.x << "," << p.y);
      if (rho < 0.8 * radius) {
        ++inside;
        REQUIRE(img.valueAt(px, py) == 1000.f);
        REQUIRE(img.pixel(px, py)[0] == 1.f);
      } else if (rho > radius + 2 && std::max(std::abs(p.x), std::abs(p.y)) < n / 2.0 - 0.6) {
        ++outside;
        REQUIRE(img.valueAt(px, py) == 100.f);
        REQUIRE(img.pixel(px, py)[0] == 0.f);
      } else if (std::max(std::abs(p.x), std::abs(p.y)) > n / 2.0 + 0.6) {
        ++beyond;  // the ray misses the volume
        REQUIRE(img.pixel(px, py)[3] == 0.f);
        REQUIRE(img.pixel(px, py)[2] == 0.75f);
      }
    }
  CHECK(inside > 300);
  CHECK(outside > 300);
  CHECK(beyond > 100);
}

TEST_CASE("MinIP and average of homogeneous and ramp volumes", "[engine][render][analytic]") {
  Volume slab = makeBox({8, 8, 16}, {1, 1, 1}, 7.5);
  RenderSettings s;
  s.mode = BlendMode::Average;
  Image avg = render(slab, TransferFunction(), orthoAlongZ(4), s, {3, 3});
  CHECK(avg.valueAt(1, 1) == Approx(7.5).epsilon(1e-6));
  // A ramp along z from 0 to 15: the length-weighted mean over the cell box is 7.5, and the
  // minimum is the first voxel (clamped half voxel at the face).
  Volume ramp = makeRamp({4, 4, 16}, {1, 1, 1}, {0, 0, 1}, 0);
  Image avgRamp = render(ramp, TransferFunction(), orthoAlongZ(2), s, {3, 3});
  CHECK(avgRamp.valueAt(1, 1) == Approx(7.5).epsilon(1e-4));
  s.mode = BlendMode::MinIp;
  s.stepMm = 0.25;
  Image minRamp = render(ramp, TransferFunction(), orthoAlongZ(2), s, {3, 3});
  CHECK(minRamp.valueAt(1, 1) == 0.f);
}

TEST_CASE("isosurface of a ramp: the hit is the plane, refined between samples", "[engine][render][analytic]") {
  // v = k along z; voxel k sits at z = −9.75 + 0.5 k mm, so v = 20.3 is the plane z = 0.4.
  Volume ramp = makeRamp({8, 8, 40}, {1, 1, 0.5}, {0, 0, 1}, 0);
  RenderSettings s;
  s.mode = BlendMode::Iso;
  s.isoValue = 20.3;
  s.stepMm = 1.7;  // coarse on purpose: the refinement must find the plane anyway
  TransferFunction tf = constantTf({0.5, 0.4, 0.3}, 1);
  s.shade = true;
  Image img = render(ramp, tf, orthoAlongZ(4), s, {3, 3});
  CHECK(img.valueAt(1, 1) == Approx(200.4).margin(1e-3));
  // The plane faces the headlight: ambient + diffuse + specular, clamped.
  const Lighting l;
  CHECK(img.pixel(1, 1)[0] == Approx(std::min(0.5 * (l.ambient + l.diffuse) + l.specular, 1.0)).margin(1e-5));
  CHECK(img.pixel(1, 1)[2] == Approx(std::min(0.3 * (l.ambient + l.diffuse) + l.specular, 1.0)).margin(1e-5));
  s.shade = false;
  Image flat = render(ramp, tf, orthoAlongZ(4), s, {3, 3});
  CHECK(flat.pixel(1, 1)[1] == Approx(0.4));
  s.isoValue = 1000;  // never reached: background
  Image none = render(ramp, tf, orthoAlongZ(4), s, {3, 3});
  CHECK(none.pixel(1, 1)[3] == 0.f);
}

TEST_CASE("shading uses the world-space gradient of anisotropic grids", "[engine][render][analytic]") {
  // v = i (x index) with 4 mm spacing along x: the gradient points along ±x, so a camera
  // looking along z sees surfaces edge-on (n·l = 0) and gets ambient light only.
  Volume ramp = makeRamp({16, 8, 8}, {4, 1, 1}, {1, 0, 0}, 0);
  TransferFunction tf = constantTf({1, 1, 1}, 0.9);
  RenderSettings s;
  s.mode = BlendMode::Iso;
  s.isoValue = 5;  // the centre ray along z starts inside (v = 7.5): hit at the entry face
  Camera side = orthoAlongZ(60);
  Image img = render(ramp, tf, side, s, {1, 1});
  CHECK(img.pixel(0, 0)[0] == Approx(Lighting{}.ambient).margin(1e-5));
  // The same surface seen face-on, from −x: fully lit.
  Camera front = Camera::lookAtCamera({-200, 0, 0}, {0, 0, 0}, {0, 0, 1}, Projection::Orthographic);
  front.orthoHeightMm = 4;
  Image lit = render(ramp, tf, front, s, {1, 1});
  const Lighting l;
  CHECK(lit.pixel(0, 0)[0] == Approx(std::min(l.ambient + l.diffuse + l.specular, 1.0)).margin(1e-5));
}

TEST_CASE("render statistics count rays and samples", "[engine][render]") {
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  RenderSettings s;
  s.mode = BlendMode::Mip;
  s.stepMm = 0.5;
  s.skipEmptySpace = false;
  RenderStats stats;
  render(slab, TransferFunction(), orthoAlongZ(4), s, {4, 4}, &stats);
  CHECK(stats.rays == 16);
  CHECK(stats.samples == 16 * 64);  // 32 mm at 0.5 mm
  CHECK(stats.width == 4);
  // With skipping, the MIP has its maximum after the first 8-voxel cell (8 samples of 0.5 mm);
  // no later cell of the constant slab can beat it.
  s.skipEmptySpace = true;
  render(slab, TransferFunction(), orthoAlongZ(4), s, {4, 4}, &stats);
  CHECK(stats.samples == 16 * 8);
}

TEST_CASE("bad render settings are rejected", "[engine][render]") {
  Volume v = makeBox({2, 2, 2}, {1, 1, 1}, 1);
  TransferFunction tf = constantTf({1, 1, 1}, 0.5);
  RenderSettings s;
  CHECK_THROWS_AS(render(v, tf, orthoAlongZ(4), s, {0, 4}), std::invalid_argument);
  s.stepMm = -1;
  CHECK_THROWS_AS(render(v, tf, orthoAlongZ(4), s, {4, 4}), std::invalid_argument);
  s.stepMm = NAN;
  CHECK_THROWS_AS(render(v, tf, orthoAlongZ(4), s, {4, 4}), std::invalid_argument);
  s.stepMm = 0;
  s.ertAlpha = 0;
  CHECK_THROWS_AS(render(v, tf, orthoAlongZ(4), s, {4, 4}), std::invalid_argument);
  s.ertAlpha = 0.99;
  CHECK_THROWS_AS(render(v, TransferFunction(), orthoAlongZ(4), s, {4, 4}), std::invalid_argument);
  CHECK_THROWS_AS(render(Volume(), tf, orthoAlongZ(4), s, {4, 4}), std::invalid_argument);
}
