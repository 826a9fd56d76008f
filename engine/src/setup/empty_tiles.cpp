#include "setup/empty_tiles.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/check.hpp"

namespace tilecast::detail {

namespace {

constexpr double kInf = INFINITY;

bool isEmptyBox(const Bounds3& b) { return !(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z); }

double maxAbs(Vec3 v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

// The union of the bounds of the cells that are not fully transparent.
Bounds3 visibleCellBox(const FrameSetup& f) {
  Bounds3 box = f.empty.visibleBox();
  if (isEmptyBox(box)) return box;  // no visible cell
  // The last cells of an axis may reach past the volume; no sample lies out there.
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::max(box.lo[a], f.voxelBox.lo[a]);
    box.hi[a] = std::min(box.hi[a], f.voxelBox.hi[a]);
  }
  return box;
}

// How far to grow the visible box, in voxels, so that rounding cannot put a sample of a ray that
// misses the grown box inside the visible one. A sample is the float o + t·d, rounded by a few ulps
// of the coordinates involved (the ray origin, which for orthographic cameras spreads over
// eye ± right ± up, and the box), and the cell it counts in is found in float too. One voxel plus
// 10⁻⁵ of those magnitudes is far beyond either. (Against the whole box, clipRay works in double.)
double marginVoxels(const FrameSetup& f) {
  const Vec3 eye = f.voxelFromWorld * f.eye + f.worldOriginInVoxel;
  const double origins = maxAbs(eye) + maxAbs(f.voxelFromWorld * f.right) + maxAbs(f.voxelFromWorld * f.up);
  const double box = std::max(maxAbs(f.voxelBox.lo), maxAbs(f.voxelBox.hi));
  return 1.0 + 1e-5 * (origins + box);
}

// The pixel offsets u (right) and v (up) in [-1, 1] of pixelRay, of a pixel column and row centre.
double pixelU(const FrameSetup& f, int px) { return 2.0 * (px + 0.5) / f.width - 1.0; }
double pixelV(const FrameSetup& f, int py) { return 1.0 - 2.0 * (py + 0.5) / f.height; }

struct ScreenRect {
  double uLo = kInf, uHi = -kInf, vLo = kInf, vHi = -kInf;
};

// The bounding rectangle, in pixel offsets, of the box's projection. A point P is on the ray of
// offsets (u, v) exactly when it projects to them: for orthographic cameras P − eye =
// u·right + v·up + t·forward; for perspective ones P − eye = t·(forward + u·right + v·up) with
// t > 0 (forward is a unit vector orthogonal to right and up). The projection of a box lies in
// the hull of its corners' projections, except under perspective when part of it is at or
// behind the eye plane: then there is no rectangle.
std::optional<ScreenRect> projectBox(const FrameSetup& f, const Bounds3& voxelBox) {
  const Mat3 worldFromVoxel = f.voxelFromWorld.inverse();
  const double rightSq = dot(f.right, f.right), upSq = dot(f.up, f.up);
  ScreenRect r;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 voxel{corner & 1 ? voxelBox.hi.x : voxelBox.lo.x, corner & 2 ? voxelBox.hi.y : voxelBox.lo.y,
                     corner & 4 ? voxelBox.hi.z : voxelBox.lo.z};
    const Vec3 d = worldFromVoxel * (voxel - f.worldOriginInVoxel) - f.eye;
    double u = dot(d, f.right) / rightSq, v = dot(d, f.up) / upSq;
    if (!f.ortho) {
      const double depth = dot(d, f.forward);
      if (!(depth > 0)) return std::nullopt;
      u /= depth;
      v /= depth;
    }
    r.uLo = std::min(r.uLo, u);
    r.uHi = std::max(r.uHi, u);
    r.vLo = std::min(r.vLo, v);
    r.vHi = std::max(r.vHi, v);
  }
  return r;
}

// Whether the closed intervals [a0, a1] and [b0, b1] share a point.
bool overlap(double a0, double a1, double b0, double b1) { return a0 <= b1 && b0 <= a1; }

}  // namespace

Bounds3 visibleVoxelBox(const FrameSetup& f) {
  Bounds3 box = f.mode == BlendMode::Composite && f.empty.enabled() ? visibleCellBox(f) : f.voxelBox;
  if (isEmptyBox(box)) return box;
  // Nothing outside the crop box is sampled.
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::max(box.lo[a], f.keptBox.lo[a]);
    box.hi[a] = std::min(box.hi[a], f.keptBox.hi[a]);
  }
  return box;
}

std::vector<std::uint8_t> findEmptyTiles(const FrameSetup& f, const TileGrid& tiles) {
  TILECAST_CHECK(tiles.width() == f.width && tiles.height() == f.height);
  Bounds3 box = visibleVoxelBox(f);
  // Nothing visible: every ray ends like a miss, whatever it crosses.
  if (isEmptyBox(box)) return std::vector<std::uint8_t>(std::size_t(tiles.count()), 1);
  std::vector<std::uint8_t> empty(std::size_t(tiles.count()), 0);
  const double margin = marginVoxels(f);
  box.lo = box.lo - Vec3{margin, margin, margin};
  box.hi = box.hi + Vec3{margin, margin, margin};
  const std::optional<ScreenRect> rect = projectBox(f, box);
  if (!rect) return empty;
  // A tile is empty when its first-to-last pixel centres miss the rectangle along either axis
  // (u grows with the column, v falls with the row).
  for (int t = 0; t < tiles.count(); ++t) {
    const TileRect r = tiles.tile(t);
    const bool rowsMiss = !overlap(pixelV(f, r.y0 + r.height - 1), pixelV(f, r.y0), rect->vLo, rect->vHi);
    const bool columnsMiss = !overlap(pixelU(f, r.x0), pixelU(f, r.x0 + r.width - 1), rect->uLo, rect->uHi);
    empty[std::size_t(t)] = rowsMiss || columnsMiss;
  }
  return empty;
}

}  // namespace tilecast::detail
