// Per-ray integration for every blend mode. Internal to the engine; templates over the voxel type
// and the mode so the sample loop has no branches on either.
#pragma once

#include <cmath>
#include <cstdint>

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
  EmptyCells empty;  // composite with skipping: cells of zero opacity
  Lighting lighting;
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

// Blinn–Phong with a headlight (light and viewer both along −dir, so the half vector is the light).
// Two-sided: a volume's gradient may face either way.
inline Vec3f shadeColour(const FrameSetup& f, Vec3f rgb, Vec3f gVoxel, Vec3f lightDir) {
  Vec3f g = f.worldGradientFromVoxel * gVoxel;
  float len2 = g.x * g.x + g.y * g.y + g.z * g.z;
  float ka = float(f.lighting.ambient), kd = float(f.lighting.diffuse), ks = float(f.lighting.specular);
  float ndl = 1.f, spec = 0.f;
  if (len2 > 1e-20f) {
    float inv = 1.f / std::sqrt(len2);
    ndl = std::fabs((g.x * lightDir.x + g.y * lightDir.y + g.z * lightDir.z) * inv);
    ndl = std::fmin(ndl, 1.f);
    spec = ks * std::pow(ndl, float(f.lighting.shininess));
  }
  float diff = ka + kd * ndl;
  return {std::fmin(rgb.x * diff + spec, 1.f), std::fmin(rgb.y * diff + spec, 1.f),
          std::fmin(rgb.z * diff + spec, 1.f)};
}

// The samples of a ray are the midpoints of segments of stepMm from the entry point; the last
// segment is shorter so the segments cover [t0, t1] exactly (a homogeneous slab then integrates
// to its closed form whatever the step).
struct Segments {
  float t0 = 0, step = 1, lastLen = 1;
  std::int64_t count = 0;
  float tAt(std::int64_t k) const {
    return k + 1 < count ? t0 + (float(k) + 0.5f) * step : t0 + float(count - 1) * step + 0.5f * lastLen;
  }
  float lenAt(std::int64_t k) const { return k + 1 < count ? step : lastLen; }
};

inline Segments makeSegments(Interval in, float stepMm) {
  Segments s;
  double len = in.t1 - in.t0;
  s.t0 = float(in.t0);
  s.step = stepMm;
  s.count = std::max<std::int64_t>(1, std::int64_t(std::ceil(len / stepMm - 1e-6)));
  s.lastLen = float(len - double(s.count - 1) * stepMm);
  if (s.lastLen <= 0) s.lastLen = 0;
  return s;
}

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
  Segments seg = makeSegments(in, f.stepMm);
  const Vec3f o{float(vray.origin.x), float(vray.origin.y), float(vray.origin.z)};
  const Vec3f d{float(vray.dir.x), float(vray.dir.y), float(vray.dir.z)};
  auto at = [&](float t) { return Vec3f{o.x + t * d.x, o.y + t * d.y, o.z + t * d.z}; };
  const Vec3f light{float(-ray.dir.x), float(-ray.dir.y), float(-ray.dir.z)};

  if constexpr (M == BlendMode::Composite) {
    // Transmission in double: with tiny steps, 1 − α in float would round the same way at every
    // sample and bias a long ray (10⁵ samples: 5·10⁻⁴ relative); colour sums stay in float.
    double tr = 1.0;
    float cr = 0.f, cg = 0.f, cb = 0.f;
    std::uint32_t taken = 0;
    const bool skipping = f.empty.enabled();
    for (std::int64_t k = 0; k < seg.count; ++k) {
      Vec3f p = at(seg.tAt(k));
      if (skipping) {
        const std::int64_t cell = f.empty.cellAt(p.x, p.y, p.z);
        if (f.empty.empty(cell)) {
          // Jump to the last sample before the ray leaves the cell; that one is looked at again,
          // so rounding at the boundary can never skip a sample of the next cell.
          float lo[3], hi[3];
          f.empty.bounds(cell, lo, hi);
          const float o3[3] = {o.x, o.y, o.z}, d3[3] = {d.x, d.y, d.z};
          float tExit = INFINITY;
          for (int a = 0; a < 3; ++a) {
            if (d3[a] > 0.f) tExit = std::fmin(tExit, (hi[a] - o3[a]) / d3[a]);
            else if (d3[a] < 0.f) tExit = std::fmin(tExit, (lo[a] - o3[a]) / d3[a]);
          }
          const float next = std::ceil((tExit - seg.t0) / seg.step - 0.5f);
          if (next - 2.f > float(k)) k = std::min<std::int64_t>(std::int64_t(next) - 2, seg.count - 1);
          continue;  // this sample is in the empty cell too: its opacity is 0
        }
      }
      ++taken;
      TfEntry e = f.table.lookup(sampler.sample(p.x, p.y, p.z));
      float a = e.alpha;
      if (k + 1 == seg.count) a = rescaleAlpha(a, seg.lastLen / seg.step);
      if (a <= 0.f) continue;
      Vec3f c{e.r, e.g, e.b};
      if constexpr (Shade) c = shadeColour(f, c, sampler.gradient(p.x, p.y, p.z), light);
      float w = float(tr) * a;
      cr += w * c.x;
      cg += w * c.y;
      cb += w * c.z;
      tr *= 1.0 - double(a);
      if (tr <= double(f.ertTransmission)) break;
    }
    out.samples = taken;
    out.r = cr; out.g = cg; out.b = cb; out.a = float(1.0 - tr);
    out.value = out.a;
  } else if constexpr (M == BlendMode::Mip || M == BlendMode::MinIp) {
    float best = M == BlendMode::Mip ? -INFINITY : INFINITY;
    for (std::int64_t k = 0; k < seg.count; ++k) {
      Vec3f p = at(seg.tAt(k));
      float v = sampler.sample(p.x, p.y, p.z);
      if constexpr (M == BlendMode::Mip) best = v > best ? v : best;
      else best = v < best ? v : best;
    }
    out.samples = std::uint32_t(seg.count);
    out.value = best;
    float gray = std::fmin(std::fmax((best - f.windowLo) * f.windowScale, 0.f), 1.f);
    out.r = out.g = out.b = gray;
    out.a = 1.f;
  } else if constexpr (M == BlendMode::Average) {
    double sum = 0, len = 0;
    for (std::int64_t k = 0; k < seg.count; ++k) {
      Vec3f p = at(seg.tAt(k));
      double l = seg.lenAt(k);
      sum += double(sampler.sample(p.x, p.y, p.z)) * l;
      len += l;
    }
    out.samples = std::uint32_t(seg.count);
    out.value = len > 0 ? float(sum / len) : 0.f;
    float gray = std::fmin(std::fmax((out.value - f.windowLo) * f.windowScale, 0.f), 1.f);
    out.r = out.g = out.b = gray;
    out.a = 1.f;
  } else if constexpr (M == BlendMode::Xray) {
    double integral = 0;  // double: hundreds of terms must stay within 1e-6 relative
    for (std::int64_t k = 0; k < seg.count; ++k) {
      Vec3f p = at(seg.tAt(k));
      double mu = std::fmax(double(sampler.sample(p.x, p.y, p.z)) - f.muZero, 0.0) * f.muPerUnit;
      integral += mu * seg.lenAt(k);
    }
    out.samples = std::uint32_t(seg.count);
    double transmission = std::exp(-integral);
    out.value = float(transmission);
    out.r = out.g = out.b = out.a = float(1.0 - transmission);
  } else if constexpr (M == BlendMode::Iso) {
    const float iso = f.isoValue;
    float tPrev = seg.t0, vPrev = 0;
    std::int64_t k = 0;
    bool found = false;
    float tHit = 0;
    for (; k < seg.count; ++k) {
      float t = seg.tAt(k);
      Vec3f p = at(t);
      float v = sampler.sample(p.x, p.y, p.z);
      if (v >= iso) {
        found = true;
        tHit = t;
        if (k > 0) {
          // Bisection on the trilinear field between the two samples, then a final secant.
          float lo = tPrev, hi = t, vlo = vPrev, vhi = v;
          for (int it = 0; it < 6; ++it) {
            float mid = 0.5f * (lo + hi);
            Vec3f pm = at(mid);
            float vm = sampler.sample(pm.x, pm.y, pm.z);
            if (vm >= iso) { hi = mid; vhi = vm; } else { lo = mid; vlo = vm; }
          }
          tHit = vhi > vlo ? lo + (hi - lo) * (iso - vlo) / (vhi - vlo) : hi;
        }
        ++k;
        break;
      }
      tPrev = t;
      vPrev = v;
    }
    out.samples = std::uint32_t(k);
    if (!found) return out;
    Vec3f p = at(tHit);
    Vec3f c = f.isoColour;
    if constexpr (Shade) c = shadeColour(f, c, sampler.gradient(p.x, p.y, p.z), light);
    out.r = c.x; out.g = c.y; out.b = c.z; out.a = 1.f;
    out.value = tHit;
  }
  return out;
}

// Checks what the caller can get wrong; throws std::invalid_argument.
void validateSettings(const RenderSettings& settings, ImageSize size);
// Everything per frame that does not depend on the pixel.
FrameSetup makeFrameSetup(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                          const RenderSettings& settings, ImageSize size);

}  // namespace tilecast::detail
