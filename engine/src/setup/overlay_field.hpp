// The fields of a scene after the first (a dose over a CT, a second scalar volume), as a frame
// samples them: each on its own grid, reached from the primary field's voxel coordinates, in which
// rays march, by one affine map.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/float_math.hpp"
#include "setup/tf_table.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::detail {

// Trilinear interpolation of `v` at voxel coordinates (x, y, z), in double, clamped to the edge
// like the primary field's sampler (integer coordinates are voxel centres; beyond [0, n − 1] the
// edge value repeats; an axis of one voxel is constant); and its gradient in the field's index
// space, by central differences one voxel apart. For the voxel type of `v`.
using OverlaySampleFn = double (*)(const Volume& v, Vec3 ijk);
using OverlayGradientFn = Vec3 (*)(const Volume& v, Vec3 ijk);
OverlaySampleFn overlaySampler(VoxelType type);
OverlayGradientFn overlayGradient(VoxelType type);

// A surface of the field at `value` (tilecast::SurfaceLevel in the frame's floats).
struct OverlaySurface {
  float value = 0;
  Vec3f colour;
  float alpha = 0;
  bool outline = false;  // SurfaceLevel::outline
};

struct OverlayField {
  std::shared_ptr<const Volume> volume;
  // The field's voxel coordinates of a point given in the primary field's: fromPrimary · p + offset.
  Mat3 fromPrimary;
  Vec3 offset;
  Bounds3 box;  // the field's cell box in its own voxel coordinates: outside it the field is absent
  struct {
    Vec3f lo, hi;
  } primaryBox;  // a box of the primary's voxel coordinates holding all of `box`
  TfTable table;  // the field's classification at the frame's step
  Mat3 worldGradientFromVoxel;  // ∇_world = D S⁻¹ ∇_index of the field's grid
  OverlaySampleFn sample = nullptr;  // for the volume's voxel type
  OverlayGradientFn gradient = nullptr;
  bool medium = true;                    // whether `table` is anywhere not transparent
  bool insideBodyOnly = false;           // drawn only where the primary is at least FrameSetup::bodyValue
  std::vector<OverlaySurface> surfaces;  // ascending values; none for most fields

  // The field's voxel coordinates of a primary-voxel point.
  Vec3 voxelOf(Vec3f primary) const {
    return fromPrimary * Vec3{double(primary.x), double(primary.y), double(primary.z)} + offset;
  }
  bool inside(Vec3 q) const {
    return q.x >= box.lo.x && q.x <= box.hi.x && q.y >= box.lo.y && q.y <= box.hi.y && q.z >= box.lo.z &&
           q.z <= box.hi.z;
  }
  // The field's value at a point of its own voxel coordinates (inside the box).
  float valueAt(Vec3 q) const { return float(sample(*volume, q)); }
  // The value whose crossings make the surfaces, at a primary-voxel point: outside the box the
  // field is 0 (no dose, outside every structure).
  float surfaceValueAt(Vec3f primary) const {
    // Most samples miss a structure's small box: the box of its box in primary coordinates
    // (grown a voxel for rounding) answers first, with the same 0.
    if (!(primary.x >= primaryBox.lo.x && primary.x <= primaryBox.hi.x && primary.y >= primaryBox.lo.y &&
          primary.y <= primaryBox.hi.y && primary.z >= primaryBox.lo.z && primary.z <= primaryBox.hi.z))
      return 0.f;
    const Vec3 q = voxelOf(primary);
    return inside(q) ? valueAt(q) : 0.f;
  }
  // Its world-space gradient there.
  Vec3f worldGradientAt(Vec3 q) const {
    const Vec3 g = worldGradientFromVoxel * gradient(*volume, q);
    return {float(g.x), float(g.y), float(g.z)};
  }
};

}  // namespace tilecast::detail
