#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "tilecast/camera.hpp"
#include "tilecast/geometry.hpp"
#include "tilecast/volume.hpp"

using namespace tilecast;

namespace {
const Bounds3 kUnit{{0, 0, 0}, {1, 1, 1}};
}

TEST_CASE("ray-box clipping: axis-parallel rays", "[engine][geometry]") {
  Interval in = clipRay({{-5, 0.5, 0.5}, {1, 0, 0}}, kUnit);
  CHECK(in.t0 == 5.0);
  CHECK(in.t1 == 6.0);
  // Outside the y slab: parallel to it, so never inside.
  CHECK(clipRay({{-5, 1.5, 0.5}, {1, 0, 0}}, kUnit).empty());
  CHECK(clipRay({{-5, -1e-12, 0.5}, {1, 0, 0}}, kUnit).empty());
  // Pointing away.
  CHECK(clipRay({{-5, 0.5, 0.5}, {-1, 0, 0}}, kUnit).empty());
  // Negative direction.
  in = clipRay({{0.5, 0.5, 7}, {0, 0, -1}}, kUnit);
  CHECK(in.t0 == 6.0);
  CHECK(in.t1 == 7.0);
}

TEST_CASE("ray-box clipping: rays along faces and edges, grazing corners", "[engine][geometry]") {
  Interval face = clipRay({{-5, 1, 0.5}, {1, 0, 0}}, kUnit);
  CHECK(face.t0 == 5.0);
  CHECK(face.t1 == 6.0);
  Interval edge = clipRay({{-5, 1, 1}, {1, 0, 0}}, kUnit);
  CHECK(edge.t0 == 5.0);
  CHECK(edge.t1 == 6.0);
  // Through the edge x = y = 0 only: a single point.
  Interval corner = clipRay({{-1, 1, 0.5}, normalize({1, -1, 0})}, kUnit);
  REQUIRE_FALSE(corner.empty());
  CHECK(corner.t0 == Approx(std::sqrt(2.0)).margin(1e-12));
  CHECK(corner.t1 - corner.t0 == Approx(0).margin(1e-12));
  // Just missing the corner.
  CHECK_FALSE(clipRay({{-1, 1.001, 0.5}, normalize({1, -1, 0})}, kUnit).empty());
  CHECK(clipRay({{-1, 0.999, 0.5}, normalize({1, -1, 0})}, kUnit).empty());
}

TEST_CASE("ray-box clipping: origin inside the box starts at tMin", "[engine][geometry]") {
  Interval in = clipRay({{0.5, 0.5, 0.5}, {0, 0, 1}}, kUnit);
  CHECK(in.t0 == 0.0);
  CHECK(in.t1 == 0.5);
  Interval diag = clipRay({{0.5, 0.5, 0.5}, normalize({1, 1, 1})}, kUnit);
  CHECK(diag.t1 == Approx(std::sqrt(0.75)));
}

TEST_CASE("ray-box clipping never yields NaN and agrees with point sampling", "[engine][geometry]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3, 4);
  std::uniform_int_distribution<int> zeroAxis(-1, 2);
  for (int n = 0; n < 2000; ++n) {
    Vec3 o{u(rng), u(rng), u(rng)};
    Vec3 d{u(rng), u(rng), u(rng)};
    int z = zeroAxis(rng);
    if (z >= 0) d[z] = 0;  // many axis-parallel components
    if (length(d) == 0) continue;
    d = normalize(d);
    Interval in = clipRay({o, d}, kUnit);
    CHECK_FALSE(std::isnan(in.t0));
    CHECK_FALSE(std::isnan(in.t1));
    if (!in.empty()) {
      Vec3 mid = o + d * (0.5 * (in.t0 + in.t1));
      for (int a = 0; a < 3; ++a) {
        CHECK(mid[a] >= -1e-9);
        CHECK(mid[a] <= 1 + 1e-9);
      }
    }
  }
}

TEST_CASE("clipping a ray by half-spaces keeps exactly the points in all of them", "[engine][geometry][clip]") {
  // Parallel to a plane: kept whole on its kept side (the plane itself included), else nothing.
  const HalfSpace floor{{0, 0, 1}, 2};
  const HalfSpace planes[] = {floor};
  CHECK(clipRay({{0, 0, 3}, {1, 0, 0}}, planes, {-5, 5}).t1 == 5);
  CHECK(clipRay({{0, 0, 2}, {1, 0, 0}}, planes, {-5, 5}).t0 == -5);
  CHECK(clipRay({{0, 0, 1.5}, {1, 0, 0}}, planes, {-5, 5}).empty());
  // Across it: cut at the plane, from either side.
  CHECK(clipRay({{0, 0, 0}, {0, 0, 1}}, planes, {0, 10}).t0 == 2);
  CHECK(clipRay({{0, 0, 0}, {0, 0, -1}}, planes, {-10, 0}).t1 == -2);
  CHECK(clipRay({{0, 0, 0}, {0, 0, 1}}, {}, {1, 3}).t1 == 3);  // no plane: the interval as it was
  // Random rays and planes: the ends of the interval are in every half-space, and the points just
  // outside it are not in one of them (or beyond the interval given).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  int kept = 0;
  for (int n = 0; n < 2000; ++n) {
    std::vector<HalfSpace> hs(std::size_t(1 + n % 4));
    for (HalfSpace& h : hs) h = {{u(rng), u(rng), u(rng)}, u(rng)};
    const Ray ray{{u(rng), u(rng), u(rng)}, normalize(Vec3{u(rng), u(rng), u(rng)})};
    const Interval given{-3, 3};
    const Interval in = clipRay(ray, hs, given);
    CHECK_FALSE(std::isnan(in.t0));
    CHECK_FALSE(std::isnan(in.t1));
    auto inside = [&](double t) {
      const Vec3 p = ray.origin + ray.dir * t;
      for (const HalfSpace& h : hs)
        if (dot(h.normal, p) < h.offset - 1e-9) return false;
      return t >= given.t0 - 1e-12 && t <= given.t1 + 1e-12;
    };
    if (in.empty()) {
      for (int i = 0; i <= 60; ++i) CHECK_FALSE(inside(-3 + 0.1 * i + 1e-7));
      continue;
    }
    ++kept;
    CHECK(inside(in.t0));
    CHECK(inside(in.t1));
    CHECK_FALSE(inside(in.t0 - 1e-6));
    CHECK_FALSE(inside(in.t1 + 1e-6));
  }
  CHECK(kept > 300);
}

TEST_CASE("grid transforms round-trip with a direction matrix", "[engine][geometry]") {
  Grid g;
  g.dims = {10, 20, 30};
  g.spacingMm = {0.5, 2, 3};
  g.originMm = {-10, 5, 7};
  double c = std::cos(0.3), s = std::sin(0.3);
  g.direction = Mat3::fromColumns({c, s, 0}, {-s, c, 0}, {0, 0, 1});
  Vec3 ijk{3.25, 7.5, 11};
  Vec3 back = g.voxelFromWorld(g.worldFromVoxel(ijk));
  CHECK(back.x == Approx(ijk.x).margin(1e-12));
  CHECK(back.y == Approx(ijk.y).margin(1e-12));
  CHECK(back.z == Approx(ijk.z).margin(1e-12));
  Mat3 m = g.worldFromVoxelLinear() * g.worldFromVoxelLinear().inverse();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) CHECK(m.m[i][j] == Approx(i == j ? 1.0 : 0.0).margin(1e-12));
}

TEST_CASE("orbit camera frames the volume and honours azimuth", "[engine][camera]") {
  Grid g;
  g.dims = {64, 64, 32};
  g.spacingMm = {1, 1, 2};
  Camera c0 = Camera::orbit(g, 0, 0, 1);
  Vec3 centre = g.centreMm();
  CHECK(length(c0.lookAt - centre) < 1e-9);
  // Default view looks along the grid's view direction with the grid's up on screen.
  CHECK(dot(normalize(c0.lookAt - c0.eye), g.viewDirection()) == Approx(1));
  CHECK(dot(normalize(c0.up), g.upDirection()) == Approx(1));
  // The bounding sphere fits the vertical field of view.
  double dist = length(c0.eye - centre);
  CHECK(std::asin(g.radiusMm() / dist) * 2 * 180 / M_PI == Approx(c0.fovYDeg));
  Camera c90 = Camera::orbit(g, 90, 0, 1);
  CHECK(dot(normalize(c90.lookAt - c90.eye), g.viewDirection()) == Approx(0).margin(1e-12));
  CHECK(length(c90.eye - centre) == Approx(dist));
  Camera up = Camera::orbit(g, 0, 89, 1);
  CHECK(dot(normalize(up.lookAt - up.eye), g.upDirection()) < -0.99);  // looking down
  CHECK_THROWS_AS(Camera::lookAtCamera({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), std::invalid_argument);
  CHECK_THROWS_AS(Camera::lookAtCamera({0, 0, 0}, {0, 0, 1}, {0, 0, 2}), std::invalid_argument);
}
