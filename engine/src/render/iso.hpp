// The isosurface integrator: the first crossing of the iso value along a ray, refined between
// samples and shaded.
#pragma once

#include <cstdint>

#include "render/ray_march.hpp"

namespace tilecast::detail {

// A cell entirely below the iso value holds no crossing; NaN never crosses.
template <bool Shade> struct IsoIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    const float iso = f.isoValue;
    std::int64_t hitK = -1, prevK = -1;
    float vPrev = 0.f, vHit = 0.f;
    std::uint32_t taken = 0;
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && f.ranges->maxOf(cell) < iso) return true;
      for (std::int64_t k = b; k < e; ++k) {
        ++taken;
        const float v = ray.valueAt(seg.tAt(k));
        if (v >= iso) {
          hitK = k;
          vHit = v;
          return false;
        }
        prevK = k;
        vPrev = v;
      }
      return true;
    });
    PixelResult out;
    if (hitK < 0) {
      out.samples = taken;
      return out;
    }
    float tHit = seg.tAt(hitK);
    if (hitK > 0) {
      if (prevK != hitK - 1) {  // the sample before the crossing was in a skipped cell
        vPrev = ray.valueAt(seg.tAt(hitK - 1));
        ++taken;
      }
      tHit = refineCrossing(ray, seg.tAt(hitK - 1), tHit, vPrev, vHit, iso);
    }
    const Vec3f c = ray.template shaded<Shade>(f.isoColour, tHit);
    out.r = c.x, out.g = c.y, out.b = c.z, out.a = 1.f;
    out.value = float(ray.tEntry + double(tHit));  // the ray parameter from the ray's origin
    out.samples = taken;
    return out;
  }

  // Bisection on the trilinear field between a sample below the iso value (lo) and one at or
  // above it (hi), then a final secant step.
  template <class S>
  static float refineCrossing(const RayMarch<S>& ray, float lo, float hi, float vlo, float vhi, float iso) {
    for (int it = 0; it < 6; ++it) {
      const float mid = 0.5f * (lo + hi);
      const float vm = ray.valueAt(mid);
      if (vm >= iso) {
        hi = mid;
        vhi = vm;
      } else {
        lo = mid;
        vlo = vm;
      }
    }
    return vhi > vlo ? lo + (hi - lo) * (iso - vlo) / (vhi - vlo) : hi;
  }
};

}  // namespace tilecast::detail
