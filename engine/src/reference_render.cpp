// The reference renderer: the same optical model as the fast path, evaluated in double precision
// with a tiny step, exact trilinear reconstruction, the exact transfer function (no table), no early
// termination and no skipping. It is written separately from raycast.hpp on purpose: it checks the
// fast path rather than sharing its mistakes. Slow by design.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "raycast.hpp"
#include "tilecast/renderer.hpp"

namespace tilecast {

namespace {

struct DoubleVolume {
  const Volume& v;
  std::int64_t n[3];
  double at(std::int64_t i, std::int64_t j, std::int64_t k) const { return v.value(i, j, k); }
  // Clamp-to-edge trilinear interpolation in index space, as the fast sampler defines it.
  double sample(Vec3 p) const {
    std::int64_t i0[3], i1[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      double x = std::clamp(p[a], 0.0, double(n[a] - 1));
      std::int64_t i = std::min<std::int64_t>(std::int64_t(x), std::max<std::int64_t>(n[a] - 2, 0));
      i0[a] = i;
      i1[a] = std::min<std::int64_t>(i + 1, n[a] - 1);
      f[a] = x - double(i);
    }
    double c00 = at(i0[0], i0[1], i0[2]) * (1 - f[0]) + at(i1[0], i0[1], i0[2]) * f[0];
    double c10 = at(i0[0], i1[1], i0[2]) * (1 - f[0]) + at(i1[0], i1[1], i0[2]) * f[0];
    double c01 = at(i0[0], i0[1], i1[2]) * (1 - f[0]) + at(i1[0], i0[1], i1[2]) * f[0];
    double c11 = at(i0[0], i1[1], i1[2]) * (1 - f[0]) + at(i1[0], i1[1], i1[2]) * f[0];
    double c0 = c00 * (1 - f[1]) + c10 * f[1], c1 = c01 * (1 - f[1]) + c11 * f[1];
    return c0 * (1 - f[2]) + c1 * f[2];
  }
  Vec3 gradient(Vec3 p) const {
    return {0.5 * (sample(p + Vec3{1, 0, 0}) - sample(p - Vec3{1, 0, 0})),
            0.5 * (sample(p + Vec3{0, 1, 0}) - sample(p - Vec3{0, 1, 0})),
            0.5 * (sample(p + Vec3{0, 0, 1}) - sample(p - Vec3{0, 0, 1}))};
  }
};

Vec3 shade(const RenderSettings& s, const Mat3& gradientToWorld, Vec3 rgb, Vec3 gVoxel, Vec3 light) {
  Vec3 g = gradientToWorld * gVoxel;
  double len = length(g);
  double ndl = 1, spec = 0;
  if (len * len > 1e-20) {
    ndl = std::min(1.0, std::abs(dot(g, light)) / len);
    spec = s.lighting.specular * std::pow(ndl, s.lighting.shininess);
  }
  double diff = s.lighting.ambient + s.lighting.diffuse * ndl;
  return {std::min(rgb.x * diff + spec, 1.0), std::min(rgb.y * diff + spec, 1.0), std::min(rgb.z * diff + spec, 1.0)};
}

}  // namespace

Image renderReference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                      const RenderSettings& settings, ImageSize size, const ReferenceOptions& options) {
  if (volume.empty()) throw std::invalid_argument("render: the volume is empty");
  detail::validateSettings(settings, size);
  // The fast path's frame geometry (pixel rays, voxel transforms), then everything else in double.
  const detail::FrameSetup f = detail::makeFrameSetup(volume, tf, camera, settings, size);
  const Grid& grid = volume.grid();
  const double fastStep = settings.stepMm > 0 ? settings.stepMm : 0.5 * minComponent(grid.spacingMm);
  if (!(options.stepMm >= 0) || !std::isfinite(options.stepMm))
    throw std::invalid_argument("render: reference step must be a finite length >= 0 mm");
  if (!(options.ertAlpha > 0 && options.ertAlpha <= 1))
    throw std::invalid_argument("render: reference early-termination opacity must be in (0, 1]");
  const double step =
      options.stepMm > 0 ? options.stepMm : std::min(fastStep, minComponent(grid.spacingMm) / 16);
  const double ertTransmission = options.ertAlpha < 1 ? 1 - options.ertAlpha : -1;
  const Mat3 gradientToWorld =
      grid.direction * Mat3::diagonal({1 / grid.spacingMm.x, 1 / grid.spacingMm.y, 1 / grid.spacingMm.z});
  const DoubleVolume dv{volume, {grid.dims[0], grid.dims[1], grid.dims[2]}};
  const ValueRange range = volume.range();
  const ValueRange window = settings.window.hi > settings.window.lo ? settings.window : range;
  const double muZero = std::isnan(settings.muZeroValue) ? range.lo : settings.muZeroValue;
  const double muPerUnit = range.hi > muZero ? settings.muPerMm / (range.hi - muZero) : 0.0;
  const BlendMode mode = settings.mode;
  if (mode == BlendMode::Composite && (tf.colourPoints().empty() || tf.opacityPoints().empty()))
    throw std::invalid_argument("render: composite mode needs a transfer function");

  Image image(size.width, size.height);
  auto tracePixel = [&](int px, int py) {
    Ray ray = detail::pixelRay(f, px, py);
    Ray vray{f.voxelFromWorld * ray.origin + f.worldOriginInVoxel, f.voxelFromWorld * ray.dir};
    Interval in = clipRay(vray, f.voxelBox, 0.0);
    double r = 0, g = 0, b = 0, a = 0, value = mode == BlendMode::Xray ? 1.0 : 0.0;
    if (!in.empty()) {
      const double len = in.t1 - in.t0;
      const std::int64_t count = std::max<std::int64_t>(1, std::int64_t(std::ceil(len / step - 1e-9)));
      const Vec3 light = -ray.dir;
      double tr = 1, best = mode == BlendMode::Mip ? -INFINITY : INFINITY, sum = 0, averaged = 0, integral = 0;
      double tPrev = in.t0;
      bool done = false;
      for (std::int64_t k = 0; k < count && !done; ++k) {
        const double segLen = k + 1 < count ? step : len - double(count - 1) * step;
        const double t = in.t0 + double(k) * step + 0.5 * segLen;
        const Vec3 p = vray.origin + vray.dir * t;
        const double v = dv.sample(p);
        switch (mode) {
          case BlendMode::Composite: {
            if (std::isnan(v)) break;  // missing data: transparent
            const double sigma = tf.sigmaPerMm(v);
            const double alpha = std::isinf(sigma) ? 1.0 : -std::expm1(-sigma * segLen);
            if (alpha <= 0) break;
            Vec3 c = tf.colour(v);
            if (settings.shade) c = shade(settings, gradientToWorld, c, dv.gradient(p), light);
            r += tr * alpha * c.x;
            g += tr * alpha * c.y;
            b += tr * alpha * c.z;
            tr *= 1 - alpha;
            if (tr <= ertTransmission) done = true;
            break;
          }
          case BlendMode::Mip: best = std::max(best, v); break;
          case BlendMode::MinIp: best = std::min(best, v); break;
          case BlendMode::Average:  // NaN is missing data
            if (!std::isnan(v)) sum += v * segLen, averaged += segLen;
            break;
          case BlendMode::Xray:  // NaN attenuates nothing
            if (v > muZero) integral += (v - muZero) * muPerUnit * segLen;
            break;
          case BlendMode::Iso:
            if (v >= settings.isoValue) {
              double lo = k > 0 ? tPrev : t, hi = t;
              for (int it = 0; it < 60 && k > 0; ++it) {  // to double precision
                double mid = 0.5 * (lo + hi);
                (dv.sample(vray.origin + vray.dir * mid) >= settings.isoValue ? hi : lo) = mid;
              }
              Vec3 c = tf.colourPoints().empty() ? Vec3{1, 1, 1} : tf.colour(settings.isoValue);
              const Vec3 ph = vray.origin + vray.dir * hi;
              if (settings.shade) c = shade(settings, gradientToWorld, c, dv.gradient(ph), light);
              r = c.x, g = c.y, b = c.z, a = 1, value = hi;
              done = true;
            }
            tPrev = t;
            break;
        }
      }
      const double wScale = window.hi > window.lo ? 1 / (window.hi - window.lo) : 0;
      switch (mode) {
        case BlendMode::Composite: a = 1 - tr; value = a; break;
        case BlendMode::Average:
          if (!(averaged > 0)) break;  // nothing but NaN: a miss
          [[fallthrough]];
        case BlendMode::Mip:
        case BlendMode::MinIp:
          value = mode == BlendMode::Average ? sum / averaged : best;
          r = g = b = std::clamp((value - window.lo) * wScale, 0.0, 1.0);
          a = 1;
          break;
        case BlendMode::Xray: value = std::exp(-integral); r = g = b = a = 1 - value; break;
        case BlendMode::Iso: break;
      }
    }
    float* out = image.pixel(px, py);
    const double t = 1 - a;
    out[0] = float(r + t * settings.background.x);
    out[1] = float(g + t * settings.background.y);
    out[2] = float(b + t * settings.background.z);
    out[3] = float(a);
    image.valueAt(px, py) = float(value);
  };
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, size.height, [&](int py) {
      for (int px = 0; px < size.width; ++px) tracePixel(px, py);
    });
  });
  return image;
}

}  // namespace tilecast
