#include "setup/overlay_field.hpp"

#include <algorithm>
#include <cmath>

#include "volume/voxel_dispatch.hpp"

namespace tilecast::detail {

namespace {

// The cell (i, i + 1) of one axis holding x, clamped to [0, n − 1], and the fraction along it.
struct AxisCell {
  std::int64_t i0, i1;
  double f;
};

AxisCell axisCell(double x, std::int64_t n) {
  if (n == 1 || !(x > 0)) return {0, n > 1 ? 1 : 0, 0.0};  // NaN clamps to the first voxel, as the sampler does
  const double last = double(n - 1);
  if (x >= last) return {n - 2, n - 1, 1.0};
  const std::int64_t i = std::int64_t(x);
  return {i, i + 1, x - double(i)};
}

template <class T> double trilinearTyped(const Volume& v, Vec3 q) {
  const auto& d = v.grid().dims;
  const T* voxels = reinterpret_cast<const T*>(v.bytes().data());
  const AxisCell ax = axisCell(q.x, d[0]), ay = axisCell(q.y, d[1]), az = axisCell(q.z, d[2]);
  const std::int64_t row = d[0], slab = d[0] * d[1];
  const T* p00 = voxels + ay.i0 * row + az.i0 * slab;
  const T* p10 = voxels + ay.i1 * row + az.i0 * slab;
  const T* p01 = voxels + ay.i0 * row + az.i1 * slab;
  const T* p11 = voxels + ay.i1 * row + az.i1 * slab;
  auto lerp = [](double a, double b, double f) { return a + f * (b - a); };
  const double c00 = lerp(double(p00[ax.i0]), double(p00[ax.i1]), ax.f);
  const double c10 = lerp(double(p10[ax.i0]), double(p10[ax.i1]), ax.f);
  const double c01 = lerp(double(p01[ax.i0]), double(p01[ax.i1]), ax.f);
  const double c11 = lerp(double(p11[ax.i0]), double(p11[ax.i1]), ax.f);
  return lerp(lerp(c00, c10, ay.f), lerp(c01, c11, ay.f), az.f);
}

template <class T> Vec3 gradientTyped(const Volume& v, Vec3 q) {
  return {0.5 * (trilinearTyped<T>(v, {q.x + 1, q.y, q.z}) - trilinearTyped<T>(v, {q.x - 1, q.y, q.z})),
          0.5 * (trilinearTyped<T>(v, {q.x, q.y + 1, q.z}) - trilinearTyped<T>(v, {q.x, q.y - 1, q.z})),
          0.5 * (trilinearTyped<T>(v, {q.x, q.y, q.z + 1}) - trilinearTyped<T>(v, {q.x, q.y, q.z - 1}))};
}

}  // namespace

OverlaySampleFn overlaySampler(VoxelType type) {
  return withVoxelType(type, [](auto t) -> OverlaySampleFn { return &trilinearTyped<decltype(t)>; });
}

OverlayGradientFn overlayGradient(VoxelType type) {
  return withVoxelType(type, [](auto t) -> OverlayGradientFn { return &gradientTyped<decltype(t)>; });
}

}  // namespace tilecast::detail
