// Everything a frame needs that does not depend on the pixel: the camera basis, the transforms
// into voxel space, the transfer-function tables and the skipping data. Built once per frame
// (makeFrameSetup), read-only while the frame renders.
#pragma once

#include <memory>
#include <vector>

#include "core/float_math.hpp"
#include "setup/empty_cells.hpp"
#include "setup/overlay_field.hpp"
#include "setup/tf_table.hpp"
#include "setup/voxel_cells.hpp"
#include "tilecast/camera.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"
#include "volume/macrocells.hpp"

namespace tilecast::detail {

struct FrameSetup {
  int width = 0, height = 0;
  // Camera in world space; `right` and `up` are scaled so that a pixel's offset in [-1, 1]
  // maps straight onto the image plane (tangents for perspective, half sizes in mm for ortho).
  Vec3 eye, forward, right, up;
  bool ortho = false;
  // Voxel space.
  Mat3 voxelFromWorld;  // linear part
  Vec3 worldOriginInVoxel;
  Bounds3 voxelBox;
  // The crop box and clip planes as half-spaces of voxel space (none: everything is kept), and
  // the box of voxel space that holds every kept point (voxelBox without a crop).
  std::vector<HalfSpace> kept;
  Bounds3 keptBox;
  Mat3f worldGradientFromVoxel;  // ∇_world = D S⁻¹ ∇_index
  float stepMm = 1;
  float ertTransmission = 0;  // stop once transmission drops to this
  TfTable table;
  // Composite: the scene's other fields, each drawn over the first (in scene order).
  std::vector<OverlayField> overlays;
  int surfaceFields = 0;  // how many of them have surfaces
  float bodyValue = 0;    // the primary's value at and above which a dose drawn inside the body shows
  PreIntegratedTable preint;  // composite with pre-integration (else disabled)
  // Skipping: composite reads which cells are transparent, MIP, MinIP, iso and X-ray the cells'
  // value ranges. Both empty when skipping is off.
  EmptyCells empty;
  // Point-sampled composite: inside the cells that are not empty, the voxel cells the table may
  // make visible, where they skip more than the macrocells do (else none).
  std::shared_ptr<const VoxelCells> voxelCells;
  std::shared_ptr<const Macrocells> ranges;
  Lighting lighting;
  int shininessPower = -1;  // lighting.shininess when it is a whole number in 0..256, else −1
  // Shaded composite whose table makes every value visible: a run's gradients are all needed,
  // and are read with its values (RayMarch::valuesAndGradientsAt).
  bool gradientsWithValues = false;
  Vec3 background;
  float windowLo = 0, windowScale = 1;
  double muPerUnit = 0, muZero = 0;
  float isoValue = 0;
  Vec3f isoColour{1, 1, 1};
  BlendMode mode = BlendMode::Composite;
  bool shade = true;
};

// ∇_world = D S⁻¹ ∇_index: a gradient in a grid's index space (value per voxel step) in world space.
inline Mat3 worldGradientFromIndex(const Grid& grid) {
  return grid.direction * Mat3::diagonal({1 / grid.spacingMm.x, 1 / grid.spacingMm.y, 1 / grid.spacingMm.z});
}

// The world-space ray through the centre of pixel (px, py); row 0 is the top.
inline Ray pixelRay(const FrameSetup& f, int px, int py) {
  double u = (2.0 * (px + 0.5) / f.width - 1.0);
  double v = (1.0 - 2.0 * (py + 0.5) / f.height);
  if (f.ortho) return {f.eye + f.right * u + f.up * v, f.forward};
  return {f.eye, normalize(f.forward + f.right * u + f.up * v)};
}

// The ray in the primary field's voxel index space.
inline Ray voxelRay(const FrameSetup& f, const Ray& world) {
  return {f.voxelFromWorld * world.origin + f.worldOriginInVoxel, f.voxelFromWorld * world.dir};
}

// The part of a voxel-space ray that is sampled: inside the primary's cell box, the crop box and
// on the kept side of every clip plane.
inline Interval sampledInterval(const FrameSetup& f, const Ray& vray) {
  const Interval in = clipRay(vray, f.voxelBox, 0.0);
  return f.kept.empty() || in.empty() ? in : clipRay(vray, f.kept, in);
}

// The transfer function a composite frame classifies with: the field's own, with its value axis
// shifted and scaled so that the volume's range lands on the settings' window (the same function
// when the window is the range, the default). The table of the fast path and the reference
// renderer both classify with it, so a window changes both alike.
TransferFunction windowedTransferFunction(const TransferFunction& tf, const RenderSettings& resolved, ValueRange range);

// Everything per frame that does not depend on the pixel, for settings that resolveSettings()
// made concrete (they are not checked again), including the skipping data for the settings'
// mode (from the volume's cache). A frame of the image builds voxel cells for its table (when
// they are worth testing) once a second frame asks for the same; probes off the image take them
// only where they are kept (VoxelCellsWhen). Throws std::invalid_argument only for a camera
// whose up vector is parallel to its view.
FrameSetup makeFrameSetup(const Scene& scene, const Camera& camera, const RenderSettings& resolved, ImageSize size,
                          VoxelCellsWhen voxelCells = VoxelCellsWhen::SecondAsk);

}  // namespace tilecast::detail
