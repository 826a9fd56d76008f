/// @file
/// Small value types for geometry in world space (millimetres) and voxel index space.
/// Double precision: these describe cameras and grids, not the per-sample hot loop.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

namespace tilecast {

/// A point or direction in world (mm) or voxel index space.
struct Vec3 {
  double x = 0, y = 0, z = 0;

  constexpr double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3 operator+(Vec3 b) const { return {x + b.x, y + b.y, z + b.z}; }
  constexpr Vec3 operator-(Vec3 b) const { return {x - b.x, y - b.y, z - b.z}; }
  constexpr Vec3 operator-() const { return {-x, -y, -z}; }
  constexpr Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  constexpr Vec3& operator+=(Vec3 b) { x += b.x; y += b.y; z += b.z; return *this; }
  constexpr bool operator==(const Vec3&) const = default;
};

constexpr Vec3 operator*(double s, Vec3 v) { return v * s; }
constexpr double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
constexpr Vec3 hadamard(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline double length(Vec3 v) { return std::sqrt(dot(v, v)); }
inline Vec3 normalize(Vec3 v) {
  double len = length(v);
  return len > 0 ? v / len : Vec3{};
}
inline double minComponent(Vec3 v) { return std::min({v.x, v.y, v.z}); }
inline double maxComponent(Vec3 v) { return std::max({v.x, v.y, v.z}); }

/// Row-major 3x3 matrix. Columns of a grid's direction matrix are the world
/// directions of the voxel axes i, j, k.
struct Mat3 {
  std::array<std::array<double, 3>, 3> m{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

  static constexpr Mat3 identity() { return {}; }
  static constexpr Mat3 fromColumns(Vec3 c0, Vec3 c1, Vec3 c2) {
    Mat3 r;
    for (int i = 0; i < 3; ++i) {
      r.m[i][0] = c0[i];
      r.m[i][1] = c1[i];
      r.m[i][2] = c2[i];
    }
    return r;
  }
  static constexpr Mat3 diagonal(Vec3 d) {
    Mat3 r;
    r.m = {{{d.x, 0, 0}, {0, d.y, 0}, {0, 0, d.z}}};
    return r;
  }
  constexpr Vec3 column(int j) const { return {m[0][j], m[1][j], m[2][j]}; }
  constexpr Vec3 operator*(Vec3 v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  constexpr Mat3 operator*(const Mat3& b) const {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r.m[i][j] = m[i][0] * b.m[0][j] + m[i][1] * b.m[1][j] + m[i][2] * b.m[2][j];
    return r;
  }
  constexpr Mat3 transposed() const {
    Mat3 r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.m[i][j] = m[j][i];
    return r;
  }
  constexpr double determinant() const {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  }
  /// Precondition: determinant() != 0.
  Mat3 inverse() const;
  constexpr bool operator==(const Mat3&) const = default;
};

/// An axis-aligned box.
struct Bounds3 {
  Vec3 lo, hi;
  Vec3 centre() const { return (lo + hi) * 0.5; }
  Vec3 extent() const { return hi - lo; }
};

/// A ray o + t d. Clipping returns the parametric interval inside the box.
struct Ray {
  Vec3 origin;
  Vec3 dir;
};

/// A closed interval [t0, t1] of a ray's parameter; empty when t1 < t0.
struct Interval {
  double t0 = 0, t1 = -1;
  bool empty() const { return !(t1 >= t0); }
};

/// Slab-method clip of a ray against a box, robust for axis-parallel rays
/// (a zero direction component keeps the ray inside the slab only when its
/// origin is), rays along faces and edges (the box is closed), and origins
/// inside the box (t0 is clamped to tMin). Never produces NaN.
Interval clipRay(const Ray& ray, const Bounds3& box, double tMin = 0.0,
                 double tMax = INFINITY);

/// The closed half-space normal·p ≥ offset: the side of the plane normal·p = offset that the
/// normal points to.
struct HalfSpace {
  Vec3 normal;
  double offset = 0;
};

/// The part of `in` on which the ray lies in every half-space (closed); `in` itself for none. A
/// ray parallel to a plane is kept whole or not at all by where its origin lies. Never NaN.
Interval clipRay(const Ray& ray, std::span<const HalfSpace> keep, Interval in);

}  // namespace tilecast
