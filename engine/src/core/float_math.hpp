// Single-precision helpers of the per-sample loop: the inlining attribute, small vector types and
// branch-free min/clamp.
#pragma once

// The sample loop's small functions must inline even where GCC's heuristics give up (the
// sampler is called from many places); a call per sample costs more than the sample.
#define TILECAST_HOT [[gnu::always_inline]] inline

namespace tilecast::detail {

struct Vec3f {
  float x, y, z;
};

struct Mat3f {
  float m[3][3];
  Vec3f operator*(Vec3f v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
};

// min, max and clamp as single instructions (std::fmin and std::fmax are library calls unless
// finite math is assumed). clampLow sends NaN to lo, as std::fmax(NaN, lo) does.
TILECAST_HOT float minOf(float a, float b) { return a < b ? a : b; }
TILECAST_HOT float clampLow(float v, float lo, float hi) {
  v = v > lo ? v : lo;
  return v < hi ? v : hi;
}

}  // namespace tilecast::detail
