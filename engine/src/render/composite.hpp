// Emission–absorption integrators: front to back with premultiplied colour, point-sampled at the
// segment midpoints or pre-integrated over each segment.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "render/ray_march.hpp"
#include "render/shading.hpp"
#include "render/simd.hpp"
#include "setup/tf_table.hpp"

namespace tilecast::detail {

// Front-to-back compositing. Transmission in double: with tiny steps, 1 − α in float would round
// the same way at every sample and bias a long ray (10⁵ samples: 5·10⁻⁴ relative); colour sums
// stay in float.
//
// Early termination: the sample after which the transmission is at most the frame's
// ertTransmission ends the ray and takes the rest of it, its weight being the transmission before
// it (not that times its opacity): what lies beyond is taken to be of its colour, and the pixel is
// opaque. Dropping the rest instead would darken every ended ray by up to ertTransmission; taking
// it as the last colour errs only by how much the rest differs from that colour (the same bound
// at worst, far less where the ray ends inside one material), which lets the quality control
// end rays earlier (quality.cpp).
struct Accumulator {
  double tr = 1.0;
  float r = 0.f, g = 0.f, b = 0.f;
  // The weight of a sample of opacity a after transmission `t`, which it updates; `ends` where the
  // sample ends the ray (it then takes the rest, and t becomes 0). Every path that defers its
  // colours (the shaded runs, the packets) weighs its samples with this, as add() does.
  static float weigh(double& t, float a, double ertTransmission, bool& ends) {
    const double next = t * (1.0 - double(a));
    ends = !(next > ertTransmission);
    const float w = ends ? float(t) : float(t) * a;
    t = ends ? 0.0 : next;
    return w;
  }
  // Adds a sample of opacity a and colour c; false once the ray is opaque enough to stop.
  bool add(float a, Vec3f c, double ertTransmission) {
    bool ends;
    const float w = weigh(tr, a, ertTransmission, ends);
    r += w * c.x;
    g += w * c.y;
    b += w * c.z;
    return !ends;
  }
  PixelResult result(std::uint32_t samples) const {
    PixelResult out;
    out.a = float(1.0 - tr);
    // Colours are at most 1, so a premultiplied channel is at most the opacity, but the float
    // sums of an ended ray's weights (about 1) can round above it.
    out.r = std::min(r, out.a), out.g = std::min(g, out.a), out.b = std::min(b, out.a);
    out.value = out.a;
    out.samples = samples;
    return out;
  }
};

// Samples are computed this many at a time: two vectors of AVX-512, four of AVX2. An opaque ray
// ends within a few runs, so few values are computed in vain (8 and 16 were slower: BENCHMARKS §9).
inline constexpr int kRunLength = 32;

// Runs of samples of the primary field alone, composited a vector at a time: samples [k, k + n),
// n ≤ kSampleRunMax, their values a vector at a time, then classified and composited in order.
// The samples of consecutive cells are one run [pending, end): whole vectors of it are composited
// as they fill (drain), the rest when something else comes next or the ray ends (flush). Each is
// false once the ray is opaque.
template <bool Shade, class S> struct PrimaryRuns {
  PrimaryRuns(const RayMarch<S>& r, Accumulator& a, std::uint32_t& t) : ray(r), acc(a), taken(t) {}
  const RayMarch<S>& ray;
  Accumulator& acc;
  std::uint32_t& taken;
  std::int64_t pending = 0, end = 0;
  float values[kSampleRunCapacity];

  bool composite(std::int64_t k, int n) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    const double ert = double(f.ertTransmission);
    // The samples that may be visible (the others have opacity 0): sample k + at[j] has values[j].
    std::int32_t at[kSampleRunCapacity];
    if constexpr (Shade) {
      // Classified first, then the gradients of the visible samples a vector at a time; where
      // every sample is visible, the gradients of all are read with the values.
      float gxs[kSampleRunCapacity], gys[kSampleRunCapacity], gzs[kSampleRunCapacity];
      const bool withValues = f.gradientsWithValues;
      int q = n;
      if (withValues) {
        ray.valuesAndGradientsAt(k, n, values, gxs, gys, gzs);
        for (int j = 0; j < n; ++j) at[j] = j;
      } else {
        q = ray.visibleValuesAt(k, n, at, values);
      }
      // Sample k + at[j]'s opacity a[j] and colour (r, g, bl)[j].
      float a[kSampleRunMax], r[kSampleRunCapacity], g[kSampleRunCapacity], bl[kSampleRunCapacity];
      for (int j = 0; j < q; ++j) {
        const TfEntry te = f.table.lookup(values[j]);
        a[j] = te.alpha, r[j] = te.r, g[j] = te.g, bl[j] = te.b;
      }
      if (q > 0 && k + at[q - 1] + 1 == seg.count) a[q - 1] = rescaleAlpha(a[q - 1], seg.lastLen / seg.step);
      // The visible ones (all of them, where every value is visible and none is missing) moved to
      // the front, in order.
      int m = 0;
      for (int j = 0; j < q; ++j) {
        if (!(a[j] > 0.f)) continue;
        if (m < j) {
          at[m] = at[j], a[m] = a[j], r[m] = r[j], g[m] = g[j], bl[m] = bl[j];
          if (withValues) gxs[m] = gxs[j], gys[m] = gys[j], gzs[m] = gzs[j];
        }
        ++m;
      }
      // Accumulator::weigh's weights and transmission, up to the sample that ends the ray:
      // transmission depends on opacity alone, so the samples after it need no gradient (an opaque
      // ray ends within a few of a run's visible samples).
      double tr = acc.tr;
      float w[kSampleRunMax];
      bool ended = false;
      for (int v = 0; v < m && !ended; ++v) {
        w[v] = Accumulator::weigh(tr, a[v], ert, ended);
        if (ended) m = v + 1;
      }
      if (m > 0 && withValues) ray.shadeBy(gxs, gys, gzs, m, r, g, bl);
      else if (m > 0) ray.shadeAll(k, at, m, r, g, bl);
      // Its colour sums, in order.
      for (int v = 0; v < m; ++v) {
        acc.r += w[v] * r[v];
        acc.g += w[v] * g[v];
        acc.b += w[v] * bl[v];
      }
      acc.tr = tr;
      if (ended) {
        taken += std::uint32_t(at[m - 1] + 1);  // the samples up to the one that ended the ray
        return false;
      }
      taken += std::uint32_t(n);
      return true;
    }
    const int q = ray.visibleValuesAt(k, n, at, values);
    for (int j = 0; j < q; ++j) {
      const TfEntry te = f.table.lookup(values[j]);
      float a = te.alpha;
      if (k + at[j] + 1 == seg.count) a = rescaleAlpha(a, seg.lastLen / seg.step);
      if (a <= 0.f) continue;
      if (!acc.add(a, ray.template shaded<Shade>({te.r, te.g, te.b}, seg.tAt(k + at[j])), ert)) {
        taken += std::uint32_t(at[j] + 1);
        return false;
      }
    }
    taken += std::uint32_t(n);
    return true;
  }
  // The run grows to `upTo`; its whole vectors are composited.
  bool drain(std::int64_t upTo) {
    end = upTo;
    for (; end - pending >= kRunLength; pending += kRunLength)
      if (!composite(pending, kRunLength)) return false;
    return true;
  }
  // The run is composited to its end, and the next starts at `next`.
  bool flush(std::int64_t next) {
    if (!drain(end)) return false;
    if (end > pending && !composite(pending, int(end - pending))) return false;
    pending = end = next;
    return true;
  }
};

// One sample per segment, at its midpoint. A cell the transfer function makes transparent holds
// only samples of opacity 0: skipping them changes nothing.
template <bool Shade> struct CompositeIntegrator {
  static constexpr bool kShade = Shade;
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    Accumulator acc;
    std::uint32_t taken = 0;
    // The samples of consecutive non-empty cells are one run (forEachCellRun's runs follow each
    // other), closed by an empty cell or the ray's end.
    PrimaryRuns<Shade, S> runs{ray, acc, taken};
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    bool open = true;
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      TILECAST_DCHECK(b == runs.end);  // runs follow each other
      if (cell >= 0 && f.empty.empty(cell)) return open = runs.flush(e);
      return open = runs.drain(e);
    }, f.empty.enabled() ? f.empty.reach() : nullptr);
    if (open) runs.flush(seg.count);
    return acc.result(taken);
  }
};

// A sample's opacity over one step as an extinction over that step, −ln(1 − α): the weight of
// its colour when media add up. Float opacities below 1 give at most 16.7; an opaque one counts 17.
inline double stepExtinction(float alpha) { return alpha < 1.f ? -std::log1p(-double(alpha)) : 17.0; }

// Composite over a scene of several fields (ARCHITECTURE.md, "Scenes and fields"): at each
// sample, the primary field's medium and that of every other field at the same world point add
// up, σ = Σσᵢ and c = Σσᵢcᵢ / σ, so α = 1 − Π(1 − αᵢ). Where one field alone is visible the sample is
// that field's classification as it is: the primary's as CompositeIntegrator composites it (one
// sample at a time here, which the vector kernels match bit for bit). Shading takes the gradient of the densest field. Cells are
// skipped only where every field is transparent (setup/frame_setup.cpp: keepOverlaysVisible).
template <bool Shade> struct FusedCompositeIntegrator {
  template <class S> static PixelResult integrate(const RayMarch<S>& ray) {
    const FrameSetup& f = ray.f;
    const Segments& seg = ray.seg;
    const double ert = double(f.ertTransmission);
    Accumulator acc;
    std::uint32_t taken = 0;
    // Surfaces (isodose shells, structures): each surface field's value at the last sample it was
    // read at, so that a crossing between samples k − 1 and k is found at k, before k's medium.
    // Skipping passes neither sample of a crossing (frame_setup.cpp, keepOverlaysVisible); should
    // it pass k − 1 all the same, k − 1 is read again rather than taken from an older sample.
    std::int64_t lastK[kMaxSceneFields];
    float lastV[kMaxSceneFields];
    std::fill(lastK, lastK + kMaxSceneFields, std::int64_t(-2));
    auto crossSurfaces = [&](std::int64_t k, float t) {
      struct Hit {
        float t;
        const OverlayField* field;
        const OverlaySurface* surface;
      };
      constexpr int kMaxHits = 16;
      Hit hits[kMaxHits];
      int n = 0;
      const float ta = k > 0 ? seg.tAt(k - 1) : t;
      for (std::size_t i = 0; i < f.overlays.size(); ++i) {
        const OverlayField& o = f.overlays[i];
        if (o.surfaces.empty()) continue;
        const float vb = o.surfaceValueAt(ray.at(t));
        const float va = k == 0 ? vb : lastK[i] == k - 1 ? lastV[i] : o.surfaceValueAt(ray.at(ta));
        lastK[i] = k, lastV[i] = vb;
        if (!(va == va) || !(vb == vb) || va == vb) continue;  // NaN: no surface; equal: no crossing
        for (const OverlaySurface& l : o.surfaces) {
          if ((va < l.value) == (vb < l.value)) continue;
          // Regula falsi on the field along the ray: a secant, then a second in the half that
          // still holds the crossing.
          float lo = ta, hi = t, flo = va - l.value, fhi = vb - l.value;
          const float tm = lo + (hi - lo) * (flo / (flo - fhi));
          const float fm = o.surfaceValueAt(ray.at(tm)) - l.value;
          if ((fm < 0.f) == (flo < 0.f)) lo = tm, flo = fm;
          else hi = tm, fhi = fm;
          const Hit h{flo == fhi ? tm : lo + (hi - lo) * (flo / (flo - fhi)), &o, &l};
          if (o.insideBodyOnly && !(ray.valueAt(h.t) >= f.bodyValue)) continue;
          // In order along the ray (ties in field and level order); beyond kMaxHits in one step,
          // the farthest are dropped.
          if (n == kMaxHits && !(h.t < hits[n - 1].t)) continue;
          int at = n < kMaxHits ? n++ : kMaxHits - 1;
          while (at > 0 && h.t < hits[at - 1].t) hits[at] = hits[at - 1], --at;
          hits[at] = h;
        }
      }
      for (int j = 0; j < n; ++j) {
        const OverlaySurface& l = *hits[j].surface;
        Vec3f c = l.colour;
        float alpha = l.alpha;
        if (Shade || l.outline) {
          const Vec3 q = hits[j].field->voxelOf(ray.at(hits[j].t));
          const Vec3f g = hits[j].field->inside(q) ? hits[j].field->worldGradientAt(q) : Vec3f{0, 0, 0};
          if (l.outline) alpha *= outlineOpacityOf(g, ray.light);
          else c = shadeColourWorld(f, c, g, ray.light);
        }
        if (alpha > 0.f && !acc.add(alpha, c, ert)) return false;
      }
      return true;
    };
    auto sample = [&](std::int64_t k) {
      ++taken;
      const float t = seg.tAt(k);
      if (f.surfaceFields > 0 && !crossSurfaces(k, t)) return false;
      const Vec3f p = ray.at(t);
      const bool last = k + 1 == seg.count;
      const float lastScale = last ? seg.lastLen / seg.step : 1.f;
      const float primaryValue = ray.sampler.sample(p.x, p.y, p.z);
      const bool inBody = primaryValue >= f.bodyValue;
      TfEntry te = f.table.lookup(primaryValue);
      if (last) te.alpha = rescaleAlpha(te.alpha, lastScale);
      // The first visible field's classification is kept as it is; the weights (two logarithms)
      // are needed only once a second field is visible at the same point.
      int visible = te.alpha > 0.f ? 1 : 0;
      TfEntry first = te;
      const OverlayField* firstField = nullptr;
      Vec3 firstAt;
      double transmit = 1.0 - double(te.alpha), sumW = 0, r = 0, g = 0, b = 0, densestW = -1;
      const OverlayField* densest = nullptr;
      Vec3 densestAt;
      auto weigh = [&](const TfEntry& e, const OverlayField* field, Vec3 at) {
        const double w = stepExtinction(e.alpha);
        sumW += w, r += w * e.r, g += w * e.g, b += w * e.b;
        if (w > densestW) densestW = w, densest = field, densestAt = at;
      };
      for (const OverlayField& o : f.overlays) {
        if (!o.medium || (o.insideBodyOnly && !inBody)) continue;  // a surface only, or outside the body
        const Vec3 q = o.voxelOf(p);
        if (!o.inside(q)) continue;  // the field is absent outside its cell box
        TfEntry e = o.table.lookup(o.valueAt(q));
        if (last) e.alpha = rescaleAlpha(e.alpha, lastScale);
        if (!(e.alpha > 0.f)) continue;
        transmit *= 1.0 - double(e.alpha);
        if (visible == 0) {
          first = e, firstField = &o, firstAt = q;
        } else {
          if (visible == 1) weigh(first, firstField, firstAt);
          weigh(e, &o, q);
        }
        ++visible;
      }
      if (visible == 0) return true;
      float a = first.alpha;
      Vec3f c{first.r, first.g, first.b};
      if (visible > 1) {
        a = float(1.0 - transmit);
        c = {float(r / sumW), float(g / sumW), float(b / sumW)};
        firstField = densest, firstAt = densestAt;
      }
      if (a <= 0.f) return true;
      if constexpr (Shade) {
        // The primary's gradient when it is the densest (or only) medium here, else the field's.
        c = firstField ? shadeColourWorld(f, c, firstField->worldGradientAt(firstAt), ray.light)
                       : ray.template shaded<true>(c, t);
      }
      return acc.add(a, c, ert);
    };
    // Where no other field can be visible (EmptyCells::overlaid), the primary's samples go a
    // vector at a time as CompositeIntegrator takes them: the same classification, bit for bit,
    // as sample() gives a point where the primary alone is visible.
    PrimaryRuns<Shade, S> runs{ray, acc, taken};
    auto bySample = [&](float t) { return ray.firstSampleFrom(t); };
    bool open = true;
    forEachCellRun(ray.grid, ray.o, ray.d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      TILECAST_DCHECK(b == runs.end);
      if (cell >= 0 && f.empty.empty(cell)) return open = runs.flush(e);
      if (cell >= 0 && !f.empty.overlaid(cell)) return open = runs.drain(e);
      if (!(open = runs.flush(e))) return false;
      for (std::int64_t k = b; k < e; ++k)
        if (!(open = sample(k))) return false;
      return true;
    }, f.empty.enabled() ? f.empty.reach() : nullptr);
    if (open) runs.flush(seg.count);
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
