// The part of a ray inside the volume, cut into sample segments: what every integrator walks.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/float_math.hpp"
#include "render/cell_walk.hpp"
#include "render/sampler.hpp"
#include "render/shading.hpp"
#include "render/simd.hpp"
#include "setup/frame_setup.hpp"

namespace tilecast::detail {

// One pixel's result: colour premultiplied, before the background.
struct PixelResult {
  float r = 0, g = 0, b = 0, a = 0;
  float value = 0;
  std::uint32_t samples = 0;
  bool hit = false;
};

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

// The shading kernels' parameters (ShadeRunFn) for a frame whose shininess is a whole number.
inline ShadeParams shadeParamsOf(const FrameSetup& f, Vec3f light) {
  ShadeParams p;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) p.m[a][c] = f.worldGradientFromVoxel.m[a][c];
  p.light[0] = light.x, p.light[1] = light.y, p.light[2] = light.z;
  p.ka = float(f.lighting.ambient), p.kd = float(f.lighting.diffuse), p.ks = float(f.lighting.specular);
  p.power = f.shininessPower;
  return p;
}

// A ray clipped to the primary field's cell box, in voxel coordinates, with its sampler. The float
// part of the ray starts at its entry point, computed in double: measured from a far eye, t and
// the origin would be large and their float sum would lose the sample's position (a camera 10^7
// voxels away would sample to the nearest voxel).
template <class S> struct RayMarch {
  const FrameSetup& f;
  const S& sampler;
  Vec3f o, d;          // entry point and direction in voxel coordinates
  Vec3f light;         // towards the eye, in world space
  Segments seg;        // from the entry point (t = 0) to the exit
  double tEntry = 0;   // the entry point's parameter along the voxel-space ray
  const CellGrid* grid = nullptr;  // the cells to walk for skipping, or none

  TILECAST_HOT Vec3f at(float t) const { return Vec3f{o.x + t * d.x, o.y + t * d.y, o.z + t * d.z}; }
  TILECAST_HOT float valueAt(float t) const {
    const Vec3f p = at(t);
    return sampler.sample(p.x, p.y, p.z);
  }
  // out[i] = valueAt(seg.tAt(k + i)) for i < n ≤ kSampleRunMax (out: kSampleRunCapacity floats).
  TILECAST_HOT void valuesAt(std::int64_t k, int n, float* out) const {
    const int regular = int(std::clamp<std::int64_t>(seg.count - 1 - k, 0, n));  // before the last sample
    if (regular > 0) sampler.run(o, d, seg.t0, seg.step, k, regular, out);
    for (int i = regular; i < n; ++i) out[i] = valueAt(seg.tAt(k + i));
  }
  // valuesAt(k, n, out), and (gx, gy, gz)[i] the gradient at sample k + i (arrays of
  // kSampleRunCapacity floats), from one read of the voxels where the sampler can.
  TILECAST_HOT void valuesAndGradientsAt(std::int64_t k, int n, float* out, float* gx, float* gy, float* gz) const {
    const int regular = int(std::clamp<std::int64_t>(seg.count - 1 - k, 0, n));
    if (regular > 0) sampler.valuesAndGradients(o, d, seg.t0, seg.step, k, regular, out, gx, gy, gz);
    for (int i = regular; i < n; ++i) valueAndGradientAt(sampler, at(seg.tAt(k + i)), i, out, gx, gy, gz);
  }
  // Samples of [k, k + n) in order, among them every one that may be visible under the frame's
  // voxel cells (all of them without): idx[q] = i and out[q] = valueAt(seg.tAt(k + i)), for q
  // below the count returned (idx and out: kSampleRunCapacity values). The others have opacity 0.
  TILECAST_HOT int visibleValuesAt(std::int64_t k, int n, std::int32_t* idx, float* out) const {
    if (!f.voxelCells) {
      valuesAt(k, n, out);
      for (int i = 0; i < n; ++i) idx[i] = i;
      return n;
    }
    const int regular = int(std::clamp<std::int64_t>(seg.count - 1 - k, 0, n));
    int q = regular > 0 ? sampler.runVisible(*f.voxelCells, o, d, seg.t0, seg.step, k, regular, idx, out) : 0;
    for (int i = regular; i < n; ++i, ++q) idx[q] = i, out[q] = valueAt(seg.tAt(k + i));
    return q;
  }
  // Colours (r, g, b)[j] of samples k + at[j], j < m ≤ kSampleRunMax, shaded in place (arrays of
  // kSampleRunCapacity floats): the gradients, then Blinn–Phong, a vector at a time where the CPU
  // has the instructions, bit for bit what shaded<true> gives one at a time.
  TILECAST_HOT void shadeAll(std::int64_t k, const int* at, int m, float* r, float* g, float* b) const {
    float xs[kSampleRunCapacity], ys[kSampleRunCapacity], zs[kSampleRunCapacity];
    for (int j = 0; j < m; ++j) {
      const Vec3f p = this->at(seg.tAt(k + at[j]));
      xs[j] = p.x, ys[j] = p.y, zs[j] = p.z;
    }
    float gx[kSampleRunCapacity], gy[kSampleRunCapacity], gz[kSampleRunCapacity];
    sampler.gradients(xs, ys, zs, m, gx, gy, gz);
    shadeBy(gx, gy, gz, m, r, g, b);
  }
  // The same with the samples' gradients given.
  TILECAST_HOT void shadeBy(const float* gx, const float* gy, const float* gz, int m, float* r, float* g,
                            float* b) const {
    const ShadeRunFn kernel = sampler.shadeKernel();
    if (kernel && f.shininessPower >= 0) {
      kernel(shadeParamsOf(f, light), gx, gy, gz, m, r, g, b);
      return;
    }
    for (int j = 0; j < m; ++j) {
      const Vec3f c = shadeColour(f, {r[j], g[j], b[j]}, {gx[j], gy[j], gz[j]}, light);
      r[j] = c.x, g[j] = c.y, b[j] = c.z;
    }
  }
  template <bool Shade> TILECAST_HOT Vec3f shaded(Vec3f rgb, float t) const {
    if constexpr (Shade) {
      const Vec3f p = at(t);
      return shadeColour(f, rgb, sampler.gradient(p.x, p.y, p.z), light);
    }
    return rgb;
  }
  // The first sample at or after t, for the cell walk.
  TILECAST_HOT std::int64_t firstSampleFrom(float t) const { return seg.firstSampleFrom(t); }
};

// The grid a ray walks for skipping, or nullptr for one run of all samples.
inline const CellGrid* skipGrid(const FrameSetup& f) {
  if (f.empty.enabled()) return &f.empty.grid();
  return f.ranges ? &f.ranges->grid() : nullptr;
}

}  // namespace tilecast::detail
