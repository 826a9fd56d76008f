// Per-ray integration for every blend mode. Internal to the engine; templates over the voxel type
// and the mode so the sample loop has no branches on either.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>

#include "macrocells.hpp"
#include "sampler.hpp"
#include "tf_table.hpp"
#include "tilecast/camera.hpp"
#include "tilecast/renderer.hpp"

namespace tilecast::detail {

struct Mat3f {
  float m[3][3];
  Vec3f operator*(Vec3f v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
};

struct PixelResult {
  float r = 0, g = 0, b = 0, a = 0;
  float value = 0;
  std::uint32_t samples = 0;
  bool hit = false;
};

// Everything a frame needs, computed once, read-only while the frame renders.
struct FrameSetup {
  int width = 0, height = 0;
  // Camera in world space; `right` and `up` are scaled so that a pixel's offset in [-1, 1]
  // maps straight onto the image plane (tangents for perspective, half sizes in mm for ortho).
  Vec3 eye, forward, right, up;
  bool ortho = false;
  // Voxel space.
  Mat3 voxelFromWorld;  // linear part
  Vec3 voxelEye;        // voxelFromWorld applied to the world origin offset
  Vec3 worldOriginInVoxel;
  Bounds3 voxelBox;
  Mat3f worldGradientFromVoxel;  // ∇_world = D S⁻¹ ∇_index
  float stepMm = 1;
  float ertTransmission = 0;  // stop once transmission drops to this
  TfTable table;
  PreIntegratedTable preint;  // composite with pre-integration (else disabled)
  // Skipping: composite reads which cells are transparent, MIP, MinIP, iso and X-ray the cells'
  // value ranges. Both empty when skipping is off.
  EmptyCells empty;
  std::shared_ptr<const Macrocells> ranges;
  Lighting lighting;
  int shininessPower = -1;  // lighting.shininess when it is a whole number in 0..256, else −1
  Vec3 background;
  float windowLo = 0, windowScale = 1;
  double muPerUnit = 0, muZero = 0;
  float isoValue = 0;
  Vec3f isoColour{1, 1, 1};
  BlendMode mode = BlendMode::Composite;
  bool shade = true;
};

// The world-space ray through the centre of pixel (px, py); row 0 is the top.
inline Ray pixelRay(const FrameSetup& f, int px, int py) {
  double u = (2.0 * (px + 0.5) / f.width - 1.0);
  double v = (1.0 - 2.0 * (py + 0.5) / f.height);
  if (f.ortho) return {f.eye + f.right * u + f.up * v, f.forward};
  return {f.eye, normalize(f.forward + f.right * u + f.up * v)};
}

// x^n by squaring: a whole-number shininess needs no powf (a library call costing more than the
// rest of the shading).
TILECAST_HOT float powWhole(float x, int n) {
  float r = 1.f;
  while (n > 0) {
    if (n & 1) r *= x;
    x *= x;
    n >>= 1;
  }
  return r;
}

// Blinn–Phong with a headlight (light and viewer both along −dir, so the half vector is the light).
// Two-sided: a volume's gradient may face either way.
TILECAST_HOT Vec3f shadeColour(const FrameSetup& f, Vec3f rgb, Vec3f gVoxel, Vec3f lightDir) {
  Vec3f g = f.worldGradientFromVoxel * gVoxel;
  float len2 = g.x * g.x + g.y * g.y + g.z * g.z;
  float ka = float(f.lighting.ambient), kd = float(f.lighting.diffuse), ks = float(f.lighting.specular);
  float ndl = 1.f, spec = 0.f;
  if (len2 > 1e-20f) {
    float inv = 1.f / std::sqrt(len2);
    ndl = std::fabs((g.x * lightDir.x + g.y * lightDir.y + g.z * lightDir.z) * inv);
    ndl = minOf(ndl, 1.f);
    spec = ks * (f.shininessPower >= 0 ? powWhole(ndl, f.shininessPower) : std::pow(ndl, float(f.lighting.shininess)));
  }
  float diff = ka + kd * ndl;
  return {minOf(rgb.x * diff + spec, 1.f), minOf(rgb.y * diff + spec, 1.f), minOf(rgb.z * diff + spec, 1.f)};
}

// The samples of a ray are the midpoints of segments of stepMm from the entry point; the last
// segment is shorter so the segments cover [t0, t1] exactly (a homogeneous slab then integrates
// to its closed form whatever the step). Pre-integration reads the segments' end points instead:
// point p is at t0 + p·step, point `count` at t1.
struct Segments {
  float t0 = 0, step = 1, invStep = 1, lastLen = 1;
  std::int64_t count = 0;
  TILECAST_HOT float tAt(std::int64_t k) const {
    return k + 1 < count ? t0 + (float(k) + 0.5f) * step : t0 + float(count - 1) * step + 0.5f * lastLen;
  }
  float lenAt(std::int64_t k) const { return k + 1 < count ? step : lastLen; }
  float pointAt(std::int64_t p) const { return p < count ? t0 + float(p) * step : t0 + float(count - 1) * step + lastLen; }
  // The first sample (midpoint) at or after t, or count. Rounding may put a sample next to a cell
  // face in the neighbouring cell; the macrocells' apron covers it either way.
  TILECAST_HOT std::int64_t firstSampleFrom(float t) const {
    const float k = std::ceil((t - t0) * invStep - 0.5f);
    if (!(k < float(count - 1))) return tAt(count - 1) >= t ? count - 1 : count;
    return k > 0.f ? std::int64_t(k) : 0;
  }
  // The first end point at or after t, or count + 1.
  TILECAST_HOT std::int64_t firstPointFrom(float t) const {
    const float p = std::ceil((t - t0) * invStep);
    if (!(p < float(count))) return pointAt(count) >= t ? count : count + 1;
    return p > 0.f ? std::int64_t(p) : 0;
  }
};

inline Segments makeSegments(Interval in, float stepMm) {
  Segments s;
  double len = in.t1 - in.t0;
  s.t0 = float(in.t0);
  s.step = stepMm;
  s.invStep = 1.f / stepMm;
  s.count = std::max<std::int64_t>(1, std::int64_t(std::ceil(len / stepMm - 1e-6)));
  s.lastLen = float(len - double(s.count - 1) * stepMm);
  if (s.lastLen <= 0) s.lastLen = 0;
  return s;
}

// The grid a ray walks for skipping, or nullptr for one run of all samples.
inline const CellGrid* skipGrid(const FrameSetup& f) {
  if (f.empty.enabled()) return &f.empty.grid();
  return f.ranges ? &f.ranges->grid() : nullptr;
}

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
};

// S is a sampler (Sampler<T> or BlockedSampler<T>): anything with sample() and gradient().
template <class S, BlendMode M, bool Shade>
PixelResult tracePixel(const FrameSetup& f, const S& sampler, const Ray& ray) {
  PixelResult out;
  Ray vray{f.voxelFromWorld * (ray.origin) + f.worldOriginInVoxel, f.voxelFromWorld * ray.dir};
  Interval in = clipRay(vray, f.voxelBox, 0.0);
  if (in.empty()) {
    if constexpr (M == BlendMode::Xray) out.value = 1.f;  // nothing attenuates a miss
    return out;
  }
  out.hit = true;
  // The float part of the ray starts at its entry point, computed in double: measured from a far
  // eye, t and the origin would be large and their float sum would lose the sample's position
  // (a camera 10^7 voxels away would sample to the nearest voxel).
  const Vec3 entry = vray.origin + vray.dir * in.t0;
  const Segments seg = makeSegments({0.0, in.t1 - in.t0}, f.stepMm);
  const Vec3f o{float(entry.x), float(entry.y), float(entry.z)};
  const Vec3f d{float(vray.dir.x), float(vray.dir.y), float(vray.dir.z)};
  auto at = [&](float t) { return Vec3f{o.x + t * d.x, o.y + t * d.y, o.z + t * d.z}; };
  auto valueAt = [&](float t) {
    const Vec3f p = at(t);
    return sampler.sample(p.x, p.y, p.z);
  };
  const Vec3f light{float(-ray.dir.x), float(-ray.dir.y), float(-ray.dir.z)};
  const CellGrid* grid = skipGrid(f);
  auto bySample = [&](float t) { return seg.firstSampleFrom(t); };
  std::uint32_t taken = 0;

  if constexpr (M == BlendMode::Composite) {
    Accumulator acc;
    const double ert = double(f.ertTransmission);
    auto shaded = [&](Vec3f c, float t) {
      if constexpr (Shade) {
        const Vec3f p = at(t);
        return shadeColour(f, c, sampler.gradient(p.x, p.y, p.z), light);
      }
      return c;
    };
    if (!f.preint.enabled()) {
      // One sample per segment, at its midpoint. A cell the transfer function makes transparent
      // holds only samples of opacity 0: skipping them changes nothing.
      forEachCellRun(grid, o, d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
        if (cell >= 0 && f.empty.empty(cell)) return true;
        for (std::int64_t k = b; k < e; ++k) {
          ++taken;
          const float t = seg.tAt(k);
          const TfEntry te = f.table.lookup(valueAt(t));
          float a = te.alpha;
          if (k + 1 == seg.count) a = rescaleAlpha(a, seg.lastLen / seg.step);
          if (a <= 0.f) continue;
          if (!acc.add(a, shaded({te.r, te.g, te.b}, t), ert)) return false;
        }
        return true;
      });
    } else {
      // Segment j runs from point j to point j + 1 and is shaded at its midpoint. A segment with
      // both ends in one transparent cell is transparent (its values stay in the cell's range);
      // one that crosses a face is always integrated.
      std::int64_t known = -1;  // the point held in `last`
      PreIntegratedTable::Point last{};
      auto point = [&](std::int64_t p) {
        if (p != known) {
          ++taken;
          last = f.preint.point(valueAt(seg.pointAt(p)));
          known = p;
        }
        return last;
      };
      auto segment = [&](std::int64_t j) {
        const PreIntegratedTable::Point front = point(j), back = point(j + 1);
        const TfEntry te = f.preint.segment(front, back, seg.lenAt(j));
        if (te.alpha <= 0.f) return true;
        return acc.add(te.alpha, shaded({te.r, te.g, te.b}, seg.tAt(j)), ert);
      };
      auto byPoint = [&](float t) { return seg.firstPointFrom(t); };
      std::int64_t lastCell = -1;  // the cell of point b − 1
      forEachCellRun(grid, o, d, seg.t0, seg.count + 1, byPoint, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
        if (b == e) return true;
        // The segments ending at points [b, e); the first starts in lastCell and needs no
        // integration when both ends' cells are transparent over their joint range.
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
    }
    out.r = acc.r; out.g = acc.g; out.b = acc.b; out.a = float(1.0 - acc.tr);
    out.value = out.a;
  } else if constexpr (M == BlendMode::Mip || M == BlendMode::MinIp) {
    // A cell whose range cannot beat the best so far changes nothing.
    float best = M == BlendMode::Mip ? -INFINITY : INFINITY;
    forEachCellRun(grid, o, d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && (M == BlendMode::Mip ? f.ranges->maxOf(cell) <= best : f.ranges->minOf(cell) >= best))
        return true;
      for (std::int64_t k = b; k < e; ++k) {
        const float v = valueAt(seg.tAt(k));
        if constexpr (M == BlendMode::Mip) best = v > best ? v : best;
        else best = v < best ? v : best;
      }
      taken += std::uint32_t(e - b);
      return true;
    });
    out.value = best;
    float gray = clampLow((best - f.windowLo) * f.windowScale, 0.f, 1.f);
    out.r = out.g = out.b = gray;
    out.a = 1.f;
  } else if constexpr (M == BlendMode::Average) {
    // NaN is missing data: left out of both sums. A ray that meets nothing else is drawn as a miss.
    double sum = 0, len = 0;
    for (std::int64_t k = 0; k < seg.count; ++k) {
      const float v = valueAt(seg.tAt(k));
      if (v != v) continue;
      const double l = seg.lenAt(k);
      sum += double(v) * l;
      len += l;
    }
    taken = std::uint32_t(seg.count);
    if (!(len > 0)) {
      out.samples = taken;
      return out;
    }
    out.value = float(sum / len);
    float gray = clampLow((out.value - f.windowLo) * f.windowScale, 0.f, 1.f);
    out.r = out.g = out.b = gray;
    out.a = 1.f;
  } else if constexpr (M == BlendMode::Xray) {
    // A cell at or below the value of zero attenuation adds exactly 0 to the integral.
    double integral = 0;  // double: hundreds of terms must stay within 1e-6 relative
    forEachCellRun(grid, o, d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && double(f.ranges->maxOf(cell)) <= f.muZero) return true;
      for (std::int64_t k = b; k < e; ++k) {
        const double excess = double(valueAt(seg.tAt(k))) - f.muZero;
        const double mu = (excess > 0 ? excess : 0.0) * f.muPerUnit;  // NaN attenuates nothing
        integral += mu * seg.lenAt(k);
      }
      taken += std::uint32_t(e - b);
      return true;
    });
    double transmission = std::exp(-integral);
    out.value = float(transmission);
    out.r = out.g = out.b = out.a = float(1.0 - transmission);
  } else if constexpr (M == BlendMode::Iso) {
    // The first sample at or above the iso value; a cell entirely below it holds none.
    const float iso = f.isoValue;
    std::int64_t hitK = -1, prevK = -1;
    float vPrev = 0.f, vHit = 0.f;
    forEachCellRun(grid, o, d, seg.t0, seg.count, bySample, [&](std::int64_t b, std::int64_t e, std::int64_t cell) {
      if (cell >= 0 && f.ranges->maxOf(cell) < iso) return true;
      for (std::int64_t k = b; k < e; ++k) {
        ++taken;
        const float v = valueAt(seg.tAt(k));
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
    if (hitK < 0) {
      out.samples = taken;
      return out;
    }
    float tHit = seg.tAt(hitK);
    if (hitK > 0) {
      if (prevK != hitK - 1) {  // the sample before the crossing was in a skipped cell
        vPrev = valueAt(seg.tAt(hitK - 1));
        ++taken;
      }
      // Bisection on the trilinear field between the two samples, then a final secant.
      float lo = seg.tAt(hitK - 1), hi = tHit, vlo = vPrev, vhi = vHit;
      for (int it = 0; it < 6; ++it) {
        float mid = 0.5f * (lo + hi);
        float vm = valueAt(mid);
        if (vm >= iso) { hi = mid; vhi = vm; } else { lo = mid; vlo = vm; }
      }
      tHit = vhi > vlo ? lo + (hi - lo) * (iso - vlo) / (vhi - vlo) : hi;
    }
    Vec3f p = at(tHit);
    Vec3f c = f.isoColour;
    if constexpr (Shade) c = shadeColour(f, c, sampler.gradient(p.x, p.y, p.z), light);
    out.r = c.x; out.g = c.y; out.b = c.z; out.a = 1.f;
    out.value = float(in.t0 + double(tHit));  // the ray parameter from the ray's origin
  }
  out.samples = taken;
  return out;
}

// Checks what the caller can get wrong; throws std::invalid_argument.
void validateSettings(const RenderSettings& settings, ImageSize size);
// Everything per frame that does not depend on the pixel.
FrameSetup makeFrameSetup(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                          const RenderSettings& settings, ImageSize size);
// The macrocells the frame skips with (none if skipping is off or the mode cannot skip), from the
// volume's cache.
void attachSkipping(FrameSetup& setup, const Volume& volume, const RenderSettings& settings);

}  // namespace tilecast::detail
