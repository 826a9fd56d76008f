// The reference renderer: the same optical model as the fast path, evaluated in double precision
// with a tiny step, exact trilinear reconstruction, the exact transfer function (no table), no early
// termination and no skipping. It is written separately from the fast integrators on purpose: it
// checks them rather than sharing their mistakes. Slow by design. It splits the same way: one
// integrator per blend mode, picked once per image.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "setup/frame_setup.hpp"
#include "tilecast/reference_render.hpp"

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

// A field after the first, for composite: sampled in double where the fast path's overlay map
// puts the sample, classified by the exact transfer function.
struct RefOverlay {
  const detail::OverlayField& o;
  DoubleVolume dv;
  TransferFunction tf;
  Mat3 gradientToWorld;
};

// Everything per image, in double.
struct Reference {
  const RenderSettings& s;  // resolved
  const TransferFunction& tf;
  DoubleVolume dv;
  Mat3 gradientToWorld;
  double step = 0;
  double ertTransmission = -1;  // −1: never stop
  double muPerUnit = 0;
  double windowScale = 0;

  std::vector<RefOverlay> overlays{};

  Vec3 shade(Vec3 rgb, Vec3 p, Vec3 light) const { return shadeWorld(rgb, gradientToWorld * dv.gradient(p), light); }
  Vec3 shadeWorld(Vec3 rgb, Vec3 g, Vec3 light) const {
    double len = length(g);
    double ndl = 1, spec = 0;
    if (len * len > 1e-20) {
      ndl = std::min(1.0, std::abs(dot(g, light)) / len);
      spec = s.lighting.specular * std::pow(ndl, s.lighting.shininess);
    }
    double diff = s.lighting.ambient + s.lighting.diffuse * ndl;
    return {std::min(rgb.x * diff + spec, 1.0), std::min(rgb.y * diff + spec, 1.0), std::min(rgb.z * diff + spec, 1.0)};
  }
};

// A reference pixel before the background: colour premultiplied.
struct RefPixel {
  double r = 0, g = 0, b = 0, a = 0, value = 0;
};

// The ray inside the cell box and its segments: sample k is the midpoint of a segment of `step`
// from the entry, the last segment shorter.
struct RefRay {
  Ray vray;    // voxel space
  Vec3 light;  // world space, towards the eye
  Interval in;
  std::int64_t count = 0;
  double len = 0;
  double segLen(std::int64_t k, double step) const { return k + 1 < count ? step : len - double(count - 1) * step; }
  double tAt(std::int64_t k, double step) const { return in.t0 + double(k) * step + 0.5 * segLen(k, step); }
  Vec3 at(double t) const { return vray.origin + vray.dir * t; }
};

// The fields' media at p add up: σ = Σσᵢ, colour Σσᵢcᵢ / σ (an opaque field's own colour), shaded
// with the densest field's gradient. False where nothing is visible.
bool fusedSample(const Reference& ref, const RefRay& ray, Vec3 p, double segLen, double& alpha, Vec3& c) {
  double sum = 0, densest = 0;
  Vec3 weighted{}, gradient{}, opaqueColour{};
  bool opaque = false, primaryDensest = false;
  auto add = [&](double sigma, const TransferFunction& tf, double v, auto gradientOf) {
    if (!(sigma > 0)) return;
    const Vec3 ci = tf.colour(v);
    if (std::isinf(sigma)) {
      if (!opaque) opaqueColour = ci;
      opaque = true;
    } else {
      weighted = weighted + ci * sigma;
    }
    sum += sigma;
    if (sigma > densest) densest = sigma, gradient = gradientOf();
  };
  const double v = ref.dv.sample(p);
  if (!std::isnan(v)) {
    add(ref.tf.sigmaPerMm(v), ref.tf, v, [&] { return ref.gradientToWorld * ref.dv.gradient(p); });
    primaryDensest = densest > 0;
  }
  for (const RefOverlay& o : ref.overlays) {
    if (o.o.insideBodyOnly && !(v >= ref.s.dose.bodyValue)) continue;
    const Vec3 q = o.o.fromPrimary * p + o.o.offset;
    if (!o.o.inside(q)) continue;
    const double w = o.dv.sample(q);
    if (std::isnan(w)) continue;
    const double before = densest;
    add(o.tf.sigmaPerMm(w), o.tf, w, [&] { return o.gradientToWorld * o.dv.gradient(q); });
    if (densest > before) primaryDensest = false;
  }
  if (!(sum > 0)) return false;
  alpha = opaque ? 1.0 : -std::expm1(-sum * segLen);
  c = opaque ? opaqueColour : weighted * (1 / sum);
  if (ref.s.shade) c = primaryDensest ? ref.shade(c, p, ray.light) : ref.shadeWorld(c, gradient, ray.light);
  return true;
}

// The primary field's medium at p alone. False where it is transparent.
bool singleSample(const Reference& ref, const RefRay& ray, Vec3 p, double segLen, double& alpha, Vec3& c) {
  const double v = ref.dv.sample(p);
  if (std::isnan(v)) return false;  // missing data: transparent
  const double sigma = ref.tf.sigmaPerMm(v);
  alpha = std::isinf(sigma) ? 1.0 : -std::expm1(-sigma * segLen);
  if (alpha <= 0) return false;
  c = ref.tf.colour(v);
  if (ref.s.shade) c = ref.shade(c, p, ray.light);
  return true;
}

// A surface field's value at a primary-voxel point, 0 outside its box (NaN: missing data).
double surfaceValue(const RefOverlay& o, Vec3 p) {
  const Vec3 q = o.o.fromPrimary * p + o.o.offset;
  return o.o.inside(q) ? o.dv.sample(q) : 0.0;
}

// Composites a sample of opacity a and colour c over (r, g, b) after transmission tr, as
// Accumulator::add does in double: false where it ends the ray, taking the rest (tr becomes 0).
bool addSample(const Reference& ref, double a, Vec3 c, double& r, double& g, double& b, double& tr) {
  const double next = tr * (1 - a);
  const bool ends = next <= ref.ertTransmission;
  const double w = ends ? tr : tr * a;
  r += w * c.x, g += w * c.y, b += w * c.z;
  tr = ends ? 0 : next;
  return !ends;
}

// The surfaces crossed between samples k − 1 and k, in order along the ray, each composited as a
// translucent shell (the same regula falsi as the fast path, in double). False once the ray is
// opaque enough to stop.
bool crossSurfaces(const Reference& ref, const RefRay& ray, std::int64_t k, double& r, double& g, double& b,
                   double& tr) {
  if (k == 0) return true;
  struct Hit {
    double t;
    const RefOverlay* field;
    const detail::OverlaySurface* surface;
  };
  std::vector<Hit> hits;
  const double ta = ray.tAt(k - 1, ref.step), tb = ray.tAt(k, ref.step);
  for (const RefOverlay& o : ref.overlays) {
    if (o.o.surfaces.empty()) continue;
    const double va = surfaceValue(o, ray.at(ta)), vb = surfaceValue(o, ray.at(tb));
    if (std::isnan(va) || std::isnan(vb) || va == vb) continue;
    for (const detail::OverlaySurface& l : o.o.surfaces) {
      if ((va < l.value) == (vb < l.value)) continue;
      double lo = ta, hi = tb, flo = va - l.value, fhi = vb - l.value;
      const double tm = lo + (hi - lo) * (flo / (flo - fhi));
      const double fm = surfaceValue(o, ray.at(tm)) - l.value;
      if ((fm < 0) == (flo < 0)) lo = tm, flo = fm;
      else hi = tm, fhi = fm;
      const double th = flo == fhi ? tm : lo + (hi - lo) * (flo / (flo - fhi));
      if (o.o.insideBodyOnly && !(ref.dv.sample(ray.at(th)) >= ref.s.dose.bodyValue)) continue;
      hits.push_back({th, &o, &l});
    }
  }
  std::stable_sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return x.t < y.t; });
  for (const Hit& h : hits) {
    const detail::OverlaySurface& l = *h.surface;
    Vec3 c{l.colour.x, l.colour.y, l.colour.z};
    double a = l.alpha;
    if (ref.s.shade || l.outline) {
      const Vec3 q = h.field->o.fromPrimary * ray.at(h.t) + h.field->o.offset;
      const Vec3 grad = h.field->o.inside(q) ? h.field->gradientToWorld * h.field->dv.gradient(q) : Vec3{};
      if (l.outline) a *= length(grad) > 0 ? outlineOpacity(dot(grad, ray.light) / length(grad)) : 0.0;
      else c = ref.shadeWorld(c, grad, ray.light);
    }
    if (!addSample(ref, a, c, r, g, b, tr)) return false;
  }
  return true;
}

struct RefComposite {
  static RefPixel integrate(const Reference& ref, const RefRay& ray) {
    double r = 0, g = 0, b = 0, tr = 1;
    const auto sampleAt = ref.overlays.empty() ? singleSample : fusedSample;
    const bool surfaces = std::any_of(ref.overlays.begin(), ref.overlays.end(),
                                      [](const RefOverlay& o) { return !o.o.surfaces.empty(); });
    for (std::int64_t k = 0; k < ray.count; ++k) {
      if (surfaces && !crossSurfaces(ref, ray, k, r, g, b, tr)) break;
      double alpha = 0;
      Vec3 c;
      if (!sampleAt(ref, ray, ray.at(ray.tAt(k, ref.step)), ray.segLen(k, ref.step), alpha, c)) continue;
      if (!addSample(ref, alpha, c, r, g, b, tr)) break;
    }
    return {r, g, b, 1 - tr, 1 - tr};
  }
};

RefPixel windowed(const Reference& ref, double value) {
  const double gray = std::clamp((value - ref.s.window.lo) * ref.windowScale, 0.0, 1.0);
  return {gray, gray, gray, 1, value};
}

template <bool Max> struct RefExtremum {
  static RefPixel integrate(const Reference& ref, const RefRay& ray) {
    double best = Max ? -INFINITY : INFINITY;
    for (std::int64_t k = 0; k < ray.count; ++k) {
      const double v = ref.dv.sample(ray.at(ray.tAt(k, ref.step)));
      best = Max ? std::max(best, v) : std::min(best, v);
    }
    return windowed(ref, best);
  }
};

struct RefAverage {
  static RefPixel integrate(const Reference& ref, const RefRay& ray) {
    double sum = 0, averaged = 0;
    for (std::int64_t k = 0; k < ray.count; ++k) {
      const double segLen = ray.segLen(k, ref.step);
      const double v = ref.dv.sample(ray.at(ray.tAt(k, ref.step)));
      if (!std::isnan(v)) sum += v * segLen, averaged += segLen;  // NaN is missing data
    }
    if (!(averaged > 0)) return {};  // nothing but NaN: a miss
    return windowed(ref, sum / averaged);
  }
};

struct RefXray {
  static RefPixel integrate(const Reference& ref, const RefRay& ray) {
    double integral = 0;
    for (std::int64_t k = 0; k < ray.count; ++k) {
      const double segLen = ray.segLen(k, ref.step);
      const double v = ref.dv.sample(ray.at(ray.tAt(k, ref.step)));
      if (v > ref.s.muZeroValue) integral += (v - ref.s.muZeroValue) * ref.muPerUnit * segLen;  // NaN: nothing
    }
    const double transmission = std::exp(-integral);
    return {1 - transmission, 1 - transmission, 1 - transmission, 1 - transmission, transmission};
  }
  static RefPixel miss() { return {0, 0, 0, 0, 1}; }
};

struct RefIso {
  static RefPixel integrate(const Reference& ref, const RefRay& ray) {
    const double iso = ref.s.isoValue;
    double tPrev = ray.in.t0;
    for (std::int64_t k = 0; k < ray.count; ++k) {
      const double t = ray.tAt(k, ref.step);
      if (ref.dv.sample(ray.at(t)) >= iso) {
        double lo = k > 0 ? tPrev : t, hi = t;
        for (int it = 0; it < 60 && k > 0; ++it) {  // to double precision
          const double mid = 0.5 * (lo + hi);
          (ref.dv.sample(ray.at(mid)) >= iso ? hi : lo) = mid;
        }
        Vec3 c = ref.tf.colourPoints().empty() ? Vec3{1, 1, 1} : ref.tf.colour(iso);
        if (ref.s.shade) c = ref.shade(c, ray.at(hi), ray.light);
        return {c.x, c.y, c.z, 1, hi};
      }
      tPrev = t;
    }
    return {};
  }
};

template <class I> RefPixel refMiss() {
  if constexpr (requires { I::miss(); }) return I::miss();
  else return RefPixel{};
}

template <class I> void renderImage(const Reference& ref, const detail::FrameSetup& f, Image& image, int threads) {
  auto pixel = [&](int px, int py) {
    const Ray ray = detail::pixelRay(f, px, py);
    RefRay rr{detail::voxelRay(f, ray), -ray.dir, {}, 0, 0};
    rr.in = detail::sampledInterval(f, rr.vray);
    RefPixel p = refMiss<I>();
    if (!rr.in.empty()) {
      rr.len = rr.in.t1 - rr.in.t0;
      rr.count = std::max<std::int64_t>(1, std::int64_t(std::ceil(rr.len / ref.step - 1e-9)));
      p = I::integrate(ref, rr);
    }
    float* out = image.pixel(px, py);
    const double t = 1 - p.a;
    out[0] = float(p.r + t * ref.s.background.x);
    out[1] = float(p.g + t * ref.s.background.y);
    out[2] = float(p.b + t * ref.s.background.z);
    out[3] = float(p.a);
    image.valueAt(px, py) = float(p.value);
  };
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, image.height, [&](int py) {
      for (int px = 0; px < image.width; ++px) pixel(px, py);
    });
  });
}

}  // namespace

Image renderReference(const Scene& scene, const Camera& camera, const RenderSettings& settings, ImageSize size,
                      const ReferenceOptions& options) {
  RenderSettings s = resolveSettings(settings, scene, size);
  if (!(options.stepMm >= 0) || !std::isfinite(options.stepMm))
    throw std::invalid_argument("render: reference step must be a finite length >= 0 mm");
  if (!(options.ertAlpha > 0 && options.ertAlpha <= 1))
    throw std::invalid_argument("render: reference early-termination opacity must be in (0, 1]");
  const Field& field = scene.primary();
  const Grid& grid = field.volume->grid();
  // The fast path's frame geometry (pixel rays, voxel transforms), then everything else in double.
  const double finest = minComponent(grid.spacingMm) / 16;
  const double step = options.stepMm > 0 ? options.stepMm : s.stepMm > 0 ? std::min(s.stepMm, finest) : finest;
  RenderSettings geometryOnly = s;
  geometryOnly.skipEmptySpace = false;
  geometryOnly.stepMm = step;
  geometryOnly.ertAlpha = 1;
  const detail::FrameSetup f = detail::makeFrameSetup(scene, camera, geometryOnly, size);
  const ValueRange range = field.volume->range();
  const TransferFunction tf = detail::windowedTransferFunction(field.transferFunction, s, range);
  Reference ref{s, tf, {*field.volume, {grid.dims[0], grid.dims[1], grid.dims[2]}},
                detail::worldGradientFromIndex(grid)};
  for (std::size_t i = 0; i < f.overlays.size(); ++i) {
    const Field& other = scene.fields()[i + 1];
    const Grid& og = other.volume->grid();
    ref.overlays.push_back({f.overlays[i], {*other.volume, {og.dims[0], og.dims[1], og.dims[2]}},
                            classifyingFunction(other, s), f.overlays[i].worldGradientFromVoxel});
  }
  ref.step = step;
  ref.ertTransmission = options.ertAlpha < 1 ? 1 - options.ertAlpha : -1;
  ref.muPerUnit = range.hi > s.muZeroValue ? s.muPerMm / (range.hi - s.muZeroValue) : 0.0;
  ref.windowScale = s.window.hi > s.window.lo ? 1 / (s.window.hi - s.window.lo) : 0;

  Image image(size.width, size.height);
  switch (s.mode) {
    case BlendMode::Composite: renderImage<RefComposite>(ref, f, image, s.threads); break;
    case BlendMode::Mip: renderImage<RefExtremum<true>>(ref, f, image, s.threads); break;
    case BlendMode::MinIp: renderImage<RefExtremum<false>>(ref, f, image, s.threads); break;
    case BlendMode::Average: renderImage<RefAverage>(ref, f, image, s.threads); break;
    case BlendMode::Xray: renderImage<RefXray>(ref, f, image, s.threads); break;
    case BlendMode::Iso: renderImage<RefIso>(ref, f, image, s.threads); break;
  }
  return image;
}

}  // namespace tilecast
