#include <catch2/catch.hpp>

#include <random>

#include "render/sampler.hpp"
#include "tilecast/phantom.hpp"

using namespace tilecast;
using detail::Sampler;

TEST_CASE("trilinear interpolation reproduces a linear ramp", "[engine][sampler]") {
  const Vec3 grad{1.5, -2.0, 0.75};
  const double offset = 40;
  Volume ramp = makeRamp({9, 7, 5}, {1, 1, 1}, grad, offset);
  Sampler<float> s(ramp);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> ux(0, 8), uy(0, 6), uz(0, 4);
  for (int n = 0; n < 5000; ++n) {
    float x = ux(rng), y = uy(rng), z = uz(rng);
    double expected = offset + grad.x * x + grad.y * y + grad.z * z;
    // Exact up to float round-off of the coordinates and the lerps.
    REQUIRE(s.sample(x, y, z) == Approx(expected).margin(2e-5 * 60));
  }
  // At voxel centres the sample is the voxel, bit for bit.
  CHECK(s.sample(3, 2, 1) == float(ramp.value(3, 2, 1)));
  CHECK(s.sample(8, 6, 4) == float(ramp.value(8, 6, 4)));
}

TEST_CASE("samples outside the lattice repeat the edge", "[engine][sampler]") {
  Volume ramp = makeRamp({4, 4, 4}, {1, 1, 1}, {1, 10, 100}, 0);
  Sampler<float> s(ramp);
  CHECK(s.sample(-0.5f, 1, 2) == s.sample(0, 1, 2));
  CHECK(s.sample(3.5f, 1, 2) == s.sample(3, 1, 2));
  CHECK(s.sample(1, 1, 3.5f) == s.sample(1, 1, 3));
  CHECK(s.sample(1, -7, 1) == s.sample(1, 0, 1));
}

TEST_CASE("axes of size one are constant", "[engine][sampler]") {
  Volume flat = makeRamp({5, 1, 1}, {1, 1, 1}, {2, 0, 0}, 1);
  Sampler<float> s(flat);
  CHECK(s.sample(2.5f, 0, 0) == Approx(6.0));
  CHECK(s.sample(2.5f, 0.4f, -0.3f) == Approx(6.0));
  Volume one = makeBox({1, 1, 1}, {1, 1, 1}, 42);
  Sampler<float> s1(one);
  CHECK(s1.sample(0.3f, -0.2f, 0.1f) == 42.f);
}

TEST_CASE("the central-difference gradient of a ramp is exact", "[engine][sampler]") {
  const Vec3 grad{3, -1, 0.5};
  Volume ramp = makeRamp({12, 12, 12}, {0.5, 1, 2}, grad, 7);
  Sampler<float> s(ramp);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(1.0f, 10.0f);  // one voxel from the faces
  for (int n = 0; n < 1000; ++n) {
    auto g = s.gradient(u(rng), u(rng), u(rng));
    REQUIRE(g.x == Approx(grad.x).margin(1e-4));
    REQUIRE(g.y == Approx(grad.y).margin(1e-4));
    REQUIRE(g.z == Approx(grad.z).margin(1e-4));
  }
}

TEST_CASE("the one-cell gradient equals central differences of trilinear samples", "[engine][sampler]") {
  // Random voxels, so that no structure can hide a wrong tap; positions all over the volume,
  // faces and outside included, where the six-tap form (with its clamping) takes over.
  Volume noise(Grid{{9, 8, 7}, {1, 1, 1}}, VoxelType::F32);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> value(-100, 100);
  for (std::int64_t k = 0; k < 7; ++k)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t i = 0; i < 9; ++i) noise.setValue(i, j, k, value(rng));
  noise.updateRange();
  Sampler<float> s(noise);
  std::uniform_real_distribution<float> ux(-1, 9), uy(-1, 8), uz(-1, 7);
  int interior = 0;
  for (int n = 0; n < 20000; ++n) {
    const float x = ux(rng), y = uy(rng), z = uz(rng);
    const detail::Vec3f g = s.gradient(x, y, z), c = detail::centralGradient(s, x, y, z);
    INFO(x << ", " << y << ", " << z);
    // The same sums in another order; x ± 1 in float rounds the fraction by an ulp of x.
    REQUIRE(g.x == Approx(c.x).margin(1e-3));
    REQUIRE(g.y == Approx(c.y).margin(1e-3));
    REQUIRE(g.z == Approx(c.z).margin(1e-3));
    interior += x >= 1 && y >= 1 && z >= 1 && x < 7 && y < 6 && z < 5;
  }
  CHECK(interior > 2000);  // the one-cell form was exercised
}

TEST_CASE("native integer types sample like their float copies", "[engine][sampler]") {
  Volume ramp = makeRamp({6, 6, 6}, {1, 1, 1}, {100, -300, 500}, 1000);
  Volume i16(ramp.grid(), VoxelType::I16), u16(ramp.grid(), VoxelType::U16);
  for (std::int64_t k = 0; k < 6; ++k)
    for (std::int64_t j = 0; j < 6; ++j)
      for (std::int64_t i = 0; i < 6; ++i) {
        i16.setValue(i, j, k, ramp.value(i, j, k));
        u16.setValue(i, j, k, ramp.value(i, j, k) + 2000);
      }
  Sampler<float> sf(ramp);
  Sampler<std::int16_t> si(i16);
  Sampler<std::uint16_t> su(u16);
  for (float x : {0.f, 1.3f, 2.7f, 5.f}) {
    CHECK(si.sample(x, 2.2f, 3.9f) == Approx(sf.sample(x, 2.2f, 3.9f)).margin(1e-3));
    CHECK(su.sample(x, 2.2f, 3.9f) == Approx(sf.sample(x, 2.2f, 3.9f) + 2000).margin(1e-3));
  }
}
