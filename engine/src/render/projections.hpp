// Integrators that reduce the values along a ray to one: maximum and minimum intensity, the
// length-weighted average, and the X-ray transmission.
#pragma once

#include <cmath>
#include <cstdint>

#include "render/ray_march.hpp"

namespace tilecast::detail {

// The data value drawn through the window, opaque.
inline PixelResult windowed(const FrameSetup& f, float value, std::uint32_t samples) {
  PixelResult out;
  out.value = value;
  const float gray = clampLow((value - f.windowLo) * f.windowScale, 0.f, 1.f);
  out.r = out.g = out.b = gray;
  out.a = 1.f;
  out.samples = samples;
  return out;
}

// MIP (Max) or MinIP. A cell whose range cannot beat the best so far changes nothing; NaN never
// wins.
template <bool Max> struct ExtremumIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    float best = Max ? -INFINITY : INFINITY;
    std::uint32_t taken = 0;
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && (Max ? f.ranges->maxOf(cell) <= best : f.ranges->minOf(cell) >= best)) return true;
      for (std::int64_t k = b; k < e; ++k) {
        const float v = ray.valueAt(seg.tAt(k));
        if constexpr (Max) best = v > best ? v : best;
        else best = v < best ? v : best;
      }
      taken += std::uint32_t(e - b);
      return true;
    });
    return windowed(f, best, taken);
  }
};

// NaN is missing data: left out of both sums. A ray that meets nothing else is drawn as a miss.
// Every sample counts, so nothing is skipped.
struct AverageIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const Segments& seg = ray.seg;
    double sum = 0, len = 0;
    for (std::int64_t k = 0; k < seg.count; ++k) {
      const float v = ray.valueAt(seg.tAt(k));
      if (v != v) continue;
      const double l = seg.lenAt(k);
      sum += double(v) * l;
      len += l;
    }
    const std::uint32_t taken = std::uint32_t(seg.count);
    if (!(len > 0)) {
      PixelResult miss;
      miss.samples = taken;
      return miss;
    }
    return windowed(ray.f, float(sum / len), taken);
  }
};

// I = exp(−∫μ ds). A cell at or below the value of zero attenuation adds exactly 0 to the
// integral; NaN attenuates nothing.
struct XrayIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    double integral = 0;  // double: hundreds of terms must stay within 1e-6 relative
    std::uint32_t taken = 0;
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && double(f.ranges->maxOf(cell)) <= f.muZero) return true;
      for (std::int64_t k = b; k < e; ++k) {
        const double excess = double(ray.valueAt(seg.tAt(k))) - f.muZero;
        const double mu = (excess > 0 ? excess : 0.0) * f.muPerUnit;
        integral += mu * seg.lenAt(k);
      }
      taken += std::uint32_t(e - b);
      return true;
    });
    const double transmission = std::exp(-integral);
    PixelResult out;
    out.value = float(transmission);
    out.r = out.g = out.b = out.a = float(1.0 - transmission);
    out.samples = taken;
    return out;
  }
  // Nothing attenuates a miss.
  static PixelResult miss() {
    PixelResult out;
    out.value = 1.f;
    return out;
  }
};

}  // namespace tilecast::detail
