// Emission–absorption integrators: front to back with premultiplied colour, point-sampled at the
// segment midpoints or pre-integrated over each segment.
#pragma once

#include <algorithm>
#include <cstdint>

#include "render/ray_march.hpp"
#include "setup/tf_table.hpp"

namespace tilecast::detail {

// Front-to-back compositing. Transmission in double: with tiny steps, 1 − α in float would round
// the same way at every sample and bias a long ray (10⁵ samples: 5·10⁻⁴ relative); colour sums
// stay in float.
struct Accumulator {
  double tr = 1.0;
  float r = 0.f, g = 0.f, b = 0.f;
  // Adds a sample of opacity a and colour c; false once the ray is opaque enough to stop.
  bool add(float a, Vec3f c, double ertTransmission) {
    const float w = float(tr) * a;
    r += w * c.x;
    g += w * c.y;
    b += w * c.z;
    tr *= 1.0 - double(a);
    return tr > ertTransmission;
  }
  PixelResult result(std::uint32_t samples) const {
    PixelResult out;
    out.r = r, out.g = g, out.b = b, out.a = float(1.0 - tr);
    out.value = out.a;
    out.samples = samples;
    return out;
  }
};

// One sample per segment, at its midpoint. A cell the transfer function makes transparent holds
// only samples of opacity 0: skipping them changes nothing.
template <bool Shade> struct CompositeIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    const double ert = double(f.ertTransmission);
    Accumulator acc;
    std::uint32_t taken = 0;
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && f.empty.empty(cell)) return true;
      for (std::int64_t k = b; k < e; ++k) {
        ++taken;
        const float t = seg.tAt(k);
        const TfEntry te = f.table.lookup(ray.valueAt(t));
        float a = te.alpha;
        if (k + 1 == seg.count) a = rescaleAlpha(a, seg.lastLen / seg.step);
        if (a <= 0.f) continue;
        if (!acc.add(a, ray.template shaded<Shade>({te.r, te.g, te.b}, t), ert)) return false;
      }
      return true;
    }, f.empty.enabled() ? f.empty.reach() : nullptr);
    return acc.result(taken);
  }
};

// Segment j runs from point j to point j + 1 and is classified by the values at both ends, shaded
// at its midpoint. A segment with both ends in one transparent cell is transparent (its values
// stay in the cell's range); one that crosses a face is always integrated, unless both cells are
// transparent over their joint range.
template <bool Shade> struct PreIntegratedCompositeIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    const double ert = double(f.ertTransmission);
    Accumulator acc;
    std::uint32_t taken = 0;
    std::int64_t known = -1;  // the point held in `last`
    PreIntegratedTable::Point last{};
    auto point = [&](std::int64_t p) {
      if (p != known) {
        ++taken;
        last = f.preint.point(ray.valueAt(seg.pointAt(p)));
        known = p;
      }
      return last;
    };
    auto segment = [&](std::int64_t j) {
      const PreIntegratedTable::Point front = point(j), back = point(j + 1);
      const TfEntry te = f.preint.segment(front, back, seg.lenAt(j));
      if (te.alpha <= 0.f) return true;
      return acc.add(te.alpha, ray.template shaded<Shade>({te.r, te.g, te.b}, seg.tAt(j)), ert);
    };
    auto byPoint = [&](float t) { return seg.firstPointFrom(t); };
    std::int64_t lastCell = -1;  // the cell of point b − 1
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count + 1, byPoint, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (b == e) return true;
      // The segments ending at points [b, e); the first starts in lastCell.
      std::int64_t p = std::max<std::int64_t>(b, 1), stop = e;
      if (cell >= 0 && f.empty.empty(cell)) {
        stop = std::min(b + 1, e);
        if (lastCell >= 0 && f.empty.emptyTogether(lastCell, cell)) p = stop;
      }
      lastCell = cell;
      for (; p < stop; ++p)
        if (!segment(p - 1)) return false;
      return true;
    });
    return acc.result(taken);
  }
};

}  // namespace tilecast::detail
