#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "raycast.hpp"
#include "volume_cache.hpp"

namespace tilecast::detail {

void validateSettings(const RenderSettings& s, ImageSize size) {
  if (size.width <= 0 || size.height <= 0) throw std::invalid_argument("render: image size must be positive");
  if (std::int64_t(size.width) * size.height > (std::int64_t(1) << 28))
    throw std::invalid_argument("render: image larger than 2^28 pixels");
  if (!(s.stepMm >= 0) || !std::isfinite(s.stepMm)) throw std::invalid_argument("render: step must be positive");
  if (!(s.ertAlpha > 0 && s.ertAlpha <= 1)) throw std::invalid_argument("render: early termination alpha must be in (0, 1]");
  if (s.tileSize <= 0) throw std::invalid_argument("render: tile size must be positive");
  if (s.threads < 0) throw std::invalid_argument("render: thread count must not be negative");
  if (s.macrocellSize < 2 || s.macrocellSize > 64)
    throw std::invalid_argument("render: macrocell size must be in 2..64, got " + std::to_string(s.macrocellSize));
  if (!std::isfinite(s.isoValue)) throw std::invalid_argument("render: iso value must be finite");
  if (!(s.muPerMm >= 0) || !std::isfinite(s.muPerMm)) throw std::invalid_argument("render: mu must be a non-negative number");
}

FrameSetup makeFrameSetup(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                     const RenderSettings& s, ImageSize size) {
  const Grid& grid = volume.grid();
  FrameSetup f;
  f.width = size.width;
  f.height = size.height;
  f.eye = camera.eye;
  f.forward = normalize(camera.lookAt - camera.eye);
  Vec3 right = normalize(cross(f.forward, camera.up));
  Vec3 up = cross(right, f.forward);
  if (!(length(right) > 0)) throw std::invalid_argument("render: camera up vector is parallel to the view");
  double aspect = double(size.width) / size.height;
  f.ortho = camera.projection == Projection::Orthographic;
  double halfH = f.ortho ? camera.orthoHeightMm / 2 : std::tan(camera.fovYDeg * std::numbers::pi / 360);
  f.right = right * (halfH * aspect);
  f.up = up * halfH;

  f.voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  f.worldOriginInVoxel = f.voxelFromWorld * (Vec3{} - grid.originMm);
  f.voxelBox = grid.voxelBounds();
  Mat3 g = grid.direction * Mat3::diagonal({1 / grid.spacingMm.x, 1 / grid.spacingMm.y, 1 / grid.spacingMm.z});
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f.worldGradientFromVoxel.m[i][j] = float(g.m[i][j]);

  double step = s.stepMm > 0 ? s.stepMm : 0.5 * minComponent(grid.spacingMm);
  f.stepMm = float(step);
  f.ertTransmission = float(1.0 - s.ertAlpha);
  f.lighting = s.lighting;
  const double shininess = s.lighting.shininess;
  if (shininess >= 0 && shininess <= 256 && shininess == std::floor(shininess)) f.shininessPower = int(shininess);
  f.background = s.background;
  f.mode = s.mode;
  f.shade = s.shade;

  ValueRange range = volume.range();
  if (s.mode == BlendMode::Composite && (tf.colourPoints().empty() || tf.opacityPoints().empty()))
    throw std::invalid_argument("render: composite mode needs a transfer function");
  if (s.mode == BlendMode::Composite) f.table = TfTable(tf, range, step);
  if (s.mode == BlendMode::Composite && s.preIntegrate) f.preint = PreIntegratedTable(f.table);
  ValueRange w = s.window.hi > s.window.lo ? s.window : range;
  f.windowLo = float(w.lo);
  f.windowScale = w.hi > w.lo ? float(1.0 / (w.hi - w.lo)) : 0.f;
  f.muZero = std::isnan(s.muZeroValue) ? range.lo : s.muZeroValue;
  f.muPerUnit = range.hi > f.muZero ? s.muPerMm / (range.hi - f.muZero) : 0.0;
  f.isoValue = float(s.isoValue);
  Vec3 ic = tf.colourPoints().empty() ? Vec3{1, 1, 1} : tf.colour(s.isoValue);
  f.isoColour = {float(ic.x), float(ic.y), float(ic.z)};
  return f;
}

void attachSkipping(FrameSetup& f, const Volume& volume, const RenderSettings& s) {
  if (!s.skipEmptySpace) return;
  switch (s.mode) {
    case BlendMode::Composite:
      f.empty = EmptyCells(*volume.cache().macrocells(volume, s.macrocellSize), f.table);
      break;
    case BlendMode::Mip:
    case BlendMode::MinIp:
    case BlendMode::Iso: f.ranges = volume.cache().macrocells(volume, s.macrocellSize); break;
    case BlendMode::Xray: {
      // Only cells at or below the value of zero attenuation skip, often none (the default zero
      // is the volume's minimum); walking cells for nothing costs about 6%, so walk only when a
      // twentieth of them or more can be skipped.
      auto cells = volume.cache().macrocells(volume, s.macrocellSize);
      std::int64_t skippable = 0;
      for (std::int64_t c = 0; c < cells->cellCount(); ++c) skippable += double(cells->maxOf(c)) <= f.muZero;
      if (skippable * 20 >= cells->cellCount()) f.ranges = std::move(cells);
      break;
    }
    case BlendMode::Average: break;  // every sample counts
  }
}

}  // namespace tilecast::detail
