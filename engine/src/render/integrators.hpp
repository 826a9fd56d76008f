// Tracing one pixel: the ray's set-up, common to every blend mode, then one integrator per mode,
// chosen at compile time so that the sample loop has no branch on the mode, the shading or the
// sampler.
#pragma once

#include "core/check.hpp"
#include "render/composite.hpp"
#include "render/iso.hpp"
#include "render/projections.hpp"
#include "render/ray_march.hpp"

namespace tilecast::detail {

// An integrator's miss: what a ray that does not meet the volume shows (an integrator may define
// its own, as X-ray does).
template <class I> PixelResult missOf() {
  if constexpr (requires { I::miss(); }) return I::miss();
  else return PixelResult{};
}

// I is an integrator (CompositeIntegrator<true>, XrayIntegrator, ...), S a sampler (Sampler<T> or
// BlockedSampler<T>).
template <class I, class S> PixelResult tracePixel(const FrameSetup& f, const S& sampler, const Ray& ray) {
  const Ray vray = voxelRay(f, ray);
  const Interval in = sampledInterval(f, vray);
  if (in.empty()) return missOf<I>();
  const Vec3 entry = vray.origin + vray.dir * in.t0;
  const RayMarch<S> march{f,
                          sampler,
                          {float(entry.x), float(entry.y), float(entry.z)},
                          {float(vray.dir.x), float(vray.dir.y), float(vray.dir.z)},
                          {float(-ray.dir.x), float(-ray.dir.y), float(-ray.dir.z)},
                          makeSegments({0.0, in.t1 - in.t0}, f.stepMm),
                          in.t0,
                          skipGrid(f)};
  PixelResult out = I::integrate(march);
  out.hit = true;
  return out;
}

// fn(I{}) with I the integrator of the frame's mode, shading and pre-integration.
template <class F> decltype(auto) withIntegrator(const FrameSetup& f, F&& fn) {
  switch (f.mode) {
    case BlendMode::Composite:
      if (!f.overlays.empty())
        return f.shade ? fn(FusedCompositeIntegrator<true>{}) : fn(FusedCompositeIntegrator<false>{});
      if (f.preint.enabled())
        return f.shade ? fn(PreIntegratedCompositeIntegrator<true>{}) : fn(PreIntegratedCompositeIntegrator<false>{});
      return f.shade ? fn(CompositeIntegrator<true>{}) : fn(CompositeIntegrator<false>{});
    case BlendMode::Mip: return fn(ExtremumIntegrator<true>{});
    case BlendMode::MinIp: return fn(ExtremumIntegrator<false>{});
    case BlendMode::Average: return fn(AverageIntegrator{});
    case BlendMode::Xray: return fn(XrayIntegrator{});
    case BlendMode::Iso: return f.shade ? fn(IsoIntegrator<true>{}) : fn(IsoIntegrator<false>{});
  }
  TILECAST_CHECK(false && "unknown blend mode");
  return fn(AverageIntegrator{});
}

}  // namespace tilecast::detail
