// Blinn–Phong shading of a sample from its gradient, with a headlight.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/float_math.hpp"
#include "setup/frame_setup.hpp"

namespace tilecast::detail {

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

// Light and viewer both along −dir, so the half vector is the light. Two-sided: a volume's
// gradient may face either way.
// gWorld: the gradient in world space.
TILECAST_HOT Vec3f shadeColourWorld(const FrameSetup& f, Vec3f rgb, Vec3f g, Vec3f lightDir) {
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

// An outline's opacity (outlineOpacity()) where a surface of world gradient g meets a ray
// towards lightDir (a unit vector); 0 where the gradient vanishes and the surface has no normal.
TILECAST_HOT float outlineOpacityOf(Vec3f g, Vec3f lightDir) {
  const float len2 = g.x * g.x + g.y * g.y + g.z * g.z;
  if (!(len2 > 1e-20f)) return 0.f;
  const float cosine = std::fabs(g.x * lightDir.x + g.y * lightDir.y + g.z * lightDir.z) / std::sqrt(len2);
  return std::max(0.f, 1.f - cosine * float(1 / kOutlineCosine));
}

// gVoxel: the primary field's gradient in its index space.
TILECAST_HOT Vec3f shadeColour(const FrameSetup& f, Vec3f rgb, Vec3f gVoxel, Vec3f lightDir) {
  return shadeColourWorld(f, rgb, f.worldGradientFromVoxel * gVoxel, lightDir);
}

}  // namespace tilecast::detail
