#include "tilecast/phantom.hpp"

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <stdexcept>

#include <tbb/parallel_for.h>

namespace tilecast {

namespace {

struct Ellipsoid {
  double hu;             // added inside the ellipsoid
  double a, b, c;        // semi-axes, in units of the half field of view
  double x0, y0, z0;     // centre
  double phiDeg;         // rotation about the superior axis
};

// The modified 3D Shepp–Logan head (Kak & Slaney's geometry, Toft's contrast), with additive
// contributions in HU so that air is −1000, the skull +1000, brain 40, ventricles 10, lesions 60–80.
// Coordinates: x to the patient's left, y anterior, z superior.
constexpr Ellipsoid kHead[] = {
    {2000, 0.69, 0.92, 0.81, 0, 0, 0, 0},
    {-960, 0.6624, 0.874, 0.78, 0, -0.0184, 0, 0},
    {-30, 0.11, 0.31, 0.22, 0.22, 0, 0, -18},
    {-30, 0.16, 0.41, 0.28, -0.22, 0, 0, 18},
    {30, 0.21, 0.25, 0.41, 0, 0.35, -0.15, 0},
    {20, 0.046, 0.046, 0.05, 0, 0.1, 0.25, 0},
    {20, 0.046, 0.046, 0.05, 0, -0.1, 0.25, 0},
    {40, 0.046, 0.023, 0.05, -0.08, -0.605, 0, 0},
    {40, 0.023, 0.023, 0.02, 0, -0.606, 0, 0},
    {40, 0.023, 0.046, 0.02, 0.06, -0.605, 0, 0},
};

// Each ellipsoid as a quadratic form in phantom coordinates, precomputed once.
struct EllipsoidTest {
  double hu, x0, y0, z0, cosPhi, sinPhi, invA2, invB2, invC2;
};

std::vector<EllipsoidTest> headTests() {
  std::vector<EllipsoidTest> tests;
  for (const auto& e : kHead) {
    double phi = e.phiDeg * std::numbers::pi / 180;
    tests.push_back({e.hu, e.x0, e.y0, e.z0, std::cos(phi), std::sin(phi), 1 / (e.a * e.a), 1 / (e.b * e.b),
                     1 / (e.c * e.c)});
  }
  return tests;
}

double headHu(const std::vector<EllipsoidTest>& tests, double x, double y, double z) {
  double hu = -1000;
  for (const auto& e : tests) {
    double dx = x - e.x0, dy = y - e.y0, dz = z - e.z0;
    double u = dx * e.cosPhi + dy * e.sinPhi;
    double v = -dx * e.sinPhi + dy * e.cosPhi;
    if (u * u * e.invA2 + v * v * e.invB2 + dz * dz * e.invC2 <= 1) hu += e.hu;
  }
  return hu;
}

Grid centredGrid(std::array<std::int64_t, 3> dims, Vec3 spacing) {
  Grid g;
  g.dims = dims;
  g.spacingMm = spacing;
  g.originMm = {-0.5 * double(dims[0] - 1) * spacing.x, -0.5 * double(dims[1] - 1) * spacing.y,
                -0.5 * double(dims[2] - 1) * spacing.z};
  return g;
}

void checkSize(int n) {
  if (n < 1 || n > 1024) throw std::invalid_argument("phantom size must be in 1..1024, got " + std::to_string(n));
}


// Separable binomial blur [1 4 6 4 1]/16 (a Gaussian of σ ≈ 1 voxel) along one axis, edges clamped.
void blurAxis(std::vector<float>& f, std::array<std::int64_t, 3> dims, int axis) {
  const std::int64_t stride = axis == 0 ? 1 : (axis == 1 ? dims[0] : dims[0] * dims[1]);
  const std::int64_t len = dims[axis];
  const std::int64_t lines = dims[0] * dims[1] * dims[2] / len;
  tbb::parallel_for(std::int64_t(0), lines, [&](std::int64_t line) {
    // The first voxel of this line: enumerate the other two axes.
    std::int64_t a = line % (axis == 0 ? dims[1] : dims[0]);
    std::int64_t b = line / (axis == 0 ? dims[1] : dims[0]);
    std::int64_t base = axis == 0 ? (a * dims[0] + b * dims[0] * dims[1])
                      : axis == 1 ? (a + b * dims[0] * dims[1])
                                  : (a + b * dims[0]);
    std::vector<float> in(static_cast<std::size_t>(len));
    for (std::int64_t i = 0; i < len; ++i) in[std::size_t(i)] = f[std::size_t(base + i * stride)];
    auto at = [&](std::int64_t i) { return in[std::size_t(std::clamp<std::int64_t>(i, 0, len - 1))]; };
    for (std::int64_t i = 0; i < len; ++i)
      f[std::size_t(base + i * stride)] =
          (at(i - 2) + 4 * at(i - 1) + 6 * at(i) + 4 * at(i + 1) + at(i + 2)) / 16.f;
  });
}

}  // namespace

Volume makeSheppLogan(int n) {
  checkSize(n);
  Grid g = centredGrid({n, n, n}, Vec3{1, 1, 1} * (200.0 / n));
  g.hasPatientSpace = true;
  Volume v(g, VoxelType::I16);
  const auto tests = headTests();
  std::vector<float> hu(std::size_t(g.voxelCount()));
  // 2×2×2 supersampling, then a blur of about one voxel: edges as soft as a scanner's, so
  // shaded renders show surfaces, not the voxel staircase.
  tbb::parallel_for(0, n, [&](int k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        double sum = 0;
        for (int s = 0; s < 8; ++s) {
          double x = (i + 0.25 + 0.5 * (s & 1)) / n * 2 - 1;
          double y = (j + 0.25 + 0.5 * ((s >> 1) & 1)) / n * 2 - 1;
          double z = (k + 0.25 + 0.5 * ((s >> 2) & 1)) / n * 2 - 1;
          // Voxel j runs posterior, voxel k superior (LPS).
          sum += headHu(tests, x, -y, z);
        }
        hu[std::size_t(v.index(i, j, k))] = float(sum / 8);
      }
    }
  });
  for (int axis = 0; axis < 3; ++axis) blurAxis(hu, g.dims, axis);
  auto voxels = v.voxels<std::int16_t>();
  for (std::size_t i = 0; i < hu.size(); ++i) voxels[i] = std::int16_t(std::lround(hu[i]));
  v.updateRange();
  v.name = "phantom:shepp-logan";
  return v;
}

Volume makeBox(std::array<std::int64_t, 3> dims, Vec3 spacingMm, double value, VoxelType type) {
  Volume v(centredGrid(dims, spacingMm), type);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) v.setValue(i, j, k, value);
  v.updateRange();
  v.name = "phantom:box";
  return v;
}

Volume makeSphere(int n, double radiusFraction, double value, double background, VoxelType type) {
  checkSize(n);
  Volume v(centredGrid({n, n, n}, {1, 1, 1}), type);
  double c = 0.5 * (n - 1), r = radiusFraction * 0.5 * n;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        double d2 = (i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c);
        v.setValue(i, j, k, d2 <= r * r ? value : background);
      }
  v.updateRange();
  v.name = "phantom:sphere";
  return v;
}

Volume makeRamp(std::array<std::int64_t, 3> dims, Vec3 spacingMm, Vec3 gradient, double offset) {
  Volume v(centredGrid(dims, spacingMm), VoxelType::F32);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i)
        v.setValue(i, j, k, offset + dot(gradient, Vec3{double(i), double(j), double(k)}));
  v.updateRange();
  v.name = "phantom:ramp";
  return v;
}

Volume makeHeadDose(int n, int beams) {
  checkSize(n);
  if (beams < 1 || beams > 36) throw std::invalid_argument("head dose: beams must be in 1..36, got " + std::to_string(beams));
  // Coarser than the head of the same size and offset from its voxels, as a planning dose grid is.
  const double s = 1.3 * 200.0 / n;
  const Vec3 half{75, 97.5, 85};  // mm: the head's outer ellipsoid and a margin
  Grid g;
  for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = std::max<std::int64_t>(2, std::int64_t(std::ceil(2 * half[a] / s)) + 1);
  g.spacingMm = {s, s, s};
  for (int a = 0; a < 3; ++a) g.originMm[a] = -0.5 * double(g.dims[std::size_t(a)] - 1) * s + 0.37 * s;
  g.hasPatientSpace = true;
  // The head's outer ellipsoid in world mm (LPS: the phantom's y is anterior, world y posterior).
  const Vec3 axes{69, 92, 81};
  auto inside = [&](Vec3 p) {
    const Vec3 q{p.x / axes.x, p.y / axes.y, p.z / axes.z};
    return dot(q, q) <= 1;
  };
  // Distance from p back along −d to where the beam entered the head (p inside it).
  auto depth = [&](Vec3 p, Vec3 d) {
    const Vec3 q{p.x / axes.x, p.y / axes.y, p.z / axes.z}, e{d.x / axes.x, d.y / axes.y, d.z / axes.z};
    // |q − t·e|² = 1 for the t ≥ 0 where the backward ray leaves the ellipsoid.
    const double a = dot(e, e), b = -2 * dot(q, e), c = dot(q, q) - 1;
    return (-b + std::sqrt(std::max(0.0, b * b - 4 * a * c))) / (2 * a);
  };
  const Vec3 target{25, -15, 20};
  const double fieldHalf = 23, penumbra = 3, mu = 0.005;  // mm, mm, 1/mm
  auto edge = [&](double u) {
    return 0.5 * (std::erf((fieldHalf - u) / (std::sqrt(2.0) * penumbra)) +
                  std::erf((fieldHalf + u) / (std::sqrt(2.0) * penumbra)));
  };
  auto dose = [&](Vec3 p) {
    if (!inside(p)) return 0.0;
    double sum = 0;
    for (int b = 0; b < beams; ++b) {
      const double theta = 2 * std::numbers::pi * b / beams;
      const Vec3 d{std::cos(theta), std::sin(theta), 0}, across{-std::sin(theta), std::cos(theta), 0};
      const Vec3 r = p - target;
      sum += std::exp(-mu * depth(p, d)) * edge(dot(r, across)) * edge(r.z);
    }
    return sum;
  };
  const double scale = 60 / dose(target);  // 60 Gy at the isocentre
  Volume v(g, VoxelType::F32);
  auto voxels = v.voxels<float>();
  tbb::parallel_for(std::int64_t(0), g.dims[2], [&](std::int64_t k) {
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        voxels[std::size_t(v.index(i, j, k))] =
            float(scale * dose(g.worldFromVoxel({double(i), double(j), double(k)})));
  });
  v.updateRange();
  v.name = "phantom:head-dose";
  v.metadata.units = "GY";
  return v;
}

std::vector<std::string> phantomNames() { return {"shepp-logan", "head-dose", "box", "slab", "sphere", "ramp"}; }

Volume makePhantom(std::string_view name, int n) {
  checkSize(n);
  if (name == "shepp-logan") return makeSheppLogan(n);
  if (name == "head-dose") return makeHeadDose(n);
  if (name == "box") return makeBox({n, n, n}, {1, 1, 1}, 1.0);
  if (name == "slab") return makeBox({n, n, std::max(1, n / 8)}, {1, 1, 1}, 1.0);
  if (name == "sphere") return makeSphere(n, 0.8, 1000, 0);
  if (name == "ramp") return makeRamp({n, n, n}, {1, 1, 1}, {1, 2, 3}, 0);
  std::string known;
  for (const auto& p : phantomNames()) known += (known.empty() ? "" : ", ") + p;
  throw std::invalid_argument("unknown phantom '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace tilecast
