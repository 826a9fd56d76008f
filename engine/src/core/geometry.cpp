#include "tilecast/geometry.hpp"

#include <utility>

namespace tilecast {

Mat3 Mat3::inverse() const {
  double det = determinant();
  Mat3 r;
  auto& a = m;
  r.m[0][0] = (a[1][1] * a[2][2] - a[1][2] * a[2][1]) / det;
  r.m[0][1] = (a[0][2] * a[2][1] - a[0][1] * a[2][2]) / det;
  r.m[0][2] = (a[0][1] * a[1][2] - a[0][2] * a[1][1]) / det;
  r.m[1][0] = (a[1][2] * a[2][0] - a[1][0] * a[2][2]) / det;
  r.m[1][1] = (a[0][0] * a[2][2] - a[0][2] * a[2][0]) / det;
  r.m[1][2] = (a[0][2] * a[1][0] - a[0][0] * a[1][2]) / det;
  r.m[2][0] = (a[1][0] * a[2][1] - a[1][1] * a[2][0]) / det;
  r.m[2][1] = (a[0][1] * a[2][0] - a[0][0] * a[2][1]) / det;
  r.m[2][2] = (a[0][0] * a[1][1] - a[0][1] * a[1][0]) / det;
  return r;
}

Interval clipRay(const Ray& ray, const Bounds3& box, double tMin, double tMax) {
  double t0 = tMin, t1 = tMax;
  for (int axis = 0; axis < 3; ++axis) {
    double o = ray.origin[axis], d = ray.dir[axis];
    double lo = box.lo[axis], hi = box.hi[axis];
    if (d == 0.0) {
      // Parallel to the slab: inside (faces included) or never.
      if (o < lo || o > hi) return {};
      continue;
    }
    double inv = 1.0 / d;
    double tNear = (lo - o) * inv, tFar = (hi - o) * inv;
    if (tNear > tFar) std::swap(tNear, tFar);
    // Written so that a NaN from 0 * inf cannot win the comparison.
    t0 = tNear > t0 ? tNear : t0;
    t1 = tFar < t1 ? tFar : t1;
    if (t0 > t1) return {};
  }
  return {t0, t1};
}

Interval clipRay(const Ray& ray, std::span<const HalfSpace> keep, Interval in) {
  double t0 = in.t0, t1 = in.t1;
  for (const HalfSpace& h : keep) {
    // normal·(o + t d) ≥ offset: t ≥ t* where the ray runs along the normal, t ≤ t* against it.
    const double along = dot(h.normal, ray.dir), gap = h.offset - dot(h.normal, ray.origin);
    if (along == 0.0) {
      if (!(gap <= 0.0)) return {};
      continue;
    }
    const double t = gap / along;
    if (along > 0.0) t0 = t > t0 ? t : t0;
    else t1 = t < t1 ? t : t1;
    if (!(t0 <= t1)) return {};
  }
  return {t0, t1};
}

}  // namespace tilecast
