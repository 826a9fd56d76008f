#include "setup/frame_setup.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include "volume/volume_cache.hpp"

namespace tilecast::detail {

namespace {

// The table of `tf` over `volume`'s values at `stepMm`, kept with the volume: a frame's quality
// check builds one per step it tries, and the frames of a moving camera try the same few. Keyed by
// everything the table is made of, every number exact (hexadecimal floats).
std::shared_ptr<const TfTable> tableOf(const Volume& volume, const TransferFunction& tf, double stepMm) {
  std::string key = "tf table";
  char number[32];
  auto add = [&](double v) {
    std::snprintf(number, sizeof number, " %a", v);
    key += number;
  };
  const ValueRange range = volume.range();
  for (double v : {range.lo, range.hi, stepMm, tf.unitLengthMm(), double(tf.colourPoints().size())}) add(v);
  for (const ColourPoint& p : tf.colourPoints())
    for (double v : {p.value, p.rgb.x, p.rgb.y, p.rgb.z}) add(v);
  for (const OpacityPoint& p : tf.opacityPoints())
    for (double v : {p.value, p.alpha}) add(v);
  if (auto kept = VolumeCache::derived(volume, key)) return std::static_pointer_cast<const TfTable>(kept);
  auto table = std::make_shared<const TfTable>(tf, range, stepMm);
  VolumeCache::keep(volume, key, table);
  return table;
}

void setCamera(FrameSetup& f, const Camera& camera, ImageSize size) {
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
}

void setGrid(FrameSetup& f, const Grid& grid) {
  f.voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  f.worldOriginInVoxel = f.voxelFromWorld * (Vec3{} - grid.originMm);
  f.voxelBox = grid.voxelBounds();
  const Mat3 g = worldGradientFromIndex(grid);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f.worldGradientFromVoxel.m[i][j] = float(g.m[i][j]);
}

// The box of the eight corners of `box` carried by `map`, grown by `grow` on every side.
template <class Map> Bounds3 cornerBounds(const Bounds3& box, Map map, double grow = 0) {
  Bounds3 b{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (int c = 0; c < 8; ++c) {
    const Vec3 p = map(Vec3{c & 1 ? box.hi.x : box.lo.x, c & 2 ? box.hi.y : box.lo.y, c & 4 ? box.hi.z : box.lo.z});
    for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], p[a] - grow), b.hi[a] = std::max(b.hi[a], p[a] + grow);
  }
  return b;
}

// A world half-space n·w ≥ D in voxel coordinates: w = W (v − g) with W = worldFromVoxel and g
// the world origin in voxel space, so (Wᵀn)·v ≥ D + (Wᵀn)·g.
HalfSpace voxelHalfSpace(const FrameSetup& f, Vec3 normal, double offsetMm) {
  const Vec3 a = f.voxelFromWorld.inverse().transposed() * normal;
  return {a, offsetMm + dot(a, f.worldOriginInVoxel)};
}

void setKeptRegion(FrameSetup& f, const RenderSettings& s) {
  f.keptBox = f.voxelBox;
  if (s.cropped) {
    const Bounds3& c = s.crop;
    for (int a = 0; a < 3; ++a) {
      Vec3 n{};
      n[a] = 1;
      f.kept.push_back(voxelHalfSpace(f, n, c.lo[a]));
      n[a] = -1;
      f.kept.push_back(voxelHalfSpace(f, n, -c.hi[a]));
    }
    // The box of the crop box's corners in voxel space, within the cell box.
    const Bounds3 b = cornerBounds(c, [&](Vec3 w) { return f.voxelFromWorld * w + f.worldOriginInVoxel; });
    for (int a = 0; a < 3; ++a)
      f.keptBox.lo[a] = std::max(f.keptBox.lo[a], b.lo[a]), f.keptBox.hi[a] = std::min(f.keptBox.hi[a], b.hi[a]);
  }
  for (const ClipPlane& p : s.clipPlanes) f.kept.push_back(voxelHalfSpace(f, p.normal, p.offsetMm));
}

void setShading(FrameSetup& f, const RenderSettings& s) {
  f.lighting = s.lighting;
  const double shininess = s.lighting.shininess;
  if (shininess >= 0 && shininess <= 256 && shininess == std::floor(shininess)) f.shininessPower = int(shininess);
  f.shade = s.shade;
}

// The fields after the first, in composite mode: each reached from the primary's voxel
// coordinates (world = primary's worldFromVoxel, then the field's voxelFromWorld), classified at
// the frame's step.
void setOverlays(FrameSetup& f, const Scene& scene, const RenderSettings& s) {
  if (s.mode != BlendMode::Composite) return;
  const Grid& primary = scene.primary().volume->grid();
  const Mat3 worldFromPrimary = primary.worldFromVoxelLinear();
  f.bodyValue = float(s.dose.bodyValue);
  for (int i = 1; i < scene.size(); ++i) {
    const Field& field = scene.fields()[std::size_t(i)];
    const Grid& grid = field.volume->grid();
    OverlayField o;
    o.volume = field.volume;
    const Mat3 voxelFromWorld = grid.worldFromVoxelLinear().inverse();
    o.fromPrimary = voxelFromWorld * worldFromPrimary;
    o.offset = voxelFromWorld * (primary.originMm - grid.originMm);
    o.box = grid.voxelBounds();
    const Mat3 toPrimary = o.fromPrimary.inverse();
    const Bounds3 b = cornerBounds(o.box, [&](Vec3 q) { return toPrimary * (q - o.offset); }, 1);
    o.primaryBox = {{float(b.lo.x), float(b.lo.y), float(b.lo.z)}, {float(b.hi.x), float(b.hi.y), float(b.hi.z)}};
    const TransferFunction tf = classifyingFunction(field, s);
    o.table = *tableOf(*field.volume, tf, s.stepMm);
    o.medium = std::any_of(tf.opacityPoints().begin(), tf.opacityPoints().end(),
                           [](const OpacityPoint& p) { return p.alpha > 0; });
    for (const SurfaceLevel& l : fieldSurfaces(field, s))
      o.surfaces.push_back(
          {float(l.value), {float(l.colour.x), float(l.colour.y), float(l.colour.z)}, float(l.alpha), l.outline});
    o.worldGradientFromVoxel = worldGradientFromIndex(grid);
    o.sample = overlaySampler(field.volume->type());
    o.gradient = overlayGradient(field.volume->type());
    o.insideBodyOnly = field.kind == FieldKind::Dose && s.dose.insideBody;
    f.surfaceFields += o.surfaces.empty() ? 0 : 1;
    f.overlays.push_back(std::move(o));
  }
}

// The primary's cells where an overlay may be visible are not empty: each of the overlay's own
// visible cells, clipped to its cell box, carried into the primary's voxel coordinates (the box of
// its eight corners) and grown by a voxel for the rounding of sample positions.
//
// A surface lies where the field crosses its value: in the cells whose range holds the value
// (the edge cells also hold the 0 outside the box). The sample after a crossing, where the
// integrator finds it, is at most a step further on: those cells' boxes grow by a step too.
void keepOverlaysVisible(FrameSetup& f, const RenderSettings& s, const Grid& primary) {
  std::vector<Bounds3> boxes;
  const double stepVoxels = s.stepMm / minComponent(primary.spacingMm);
  for (const OverlayField& o : f.overlays) {
    const auto cells = VolumeCache::macrocells(*o.volume, s.macrocellSize);
    const auto own = emptyCellsOf(*o.volume, s.macrocellSize, o.table, false, EmptyCells::Reach::None);
    const CellGrid& g = own->grid();
    const Mat3 toPrimary = o.fromPrimary.inverse();
    std::int64_t cell = 0;
    for (std::int64_t k = 0; k < g.n[2]; ++k)
      for (std::int64_t j = 0; j < g.n[1]; ++j)
        for (std::int64_t i = 0; i < g.n[0]; ++i, ++cell) {
          const bool edge = i == 0 || j == 0 || k == 0 || i + 1 == g.n[0] || j + 1 == g.n[1] || k + 1 == g.n[2];
          const float lo = edge ? std::min(cells->minOf(cell), 0.f) : cells->minOf(cell);
          const float hi = edge ? std::max(cells->maxOf(cell), 0.f) : cells->maxOf(cell);
          const bool surface = std::any_of(o.surfaces.begin(), o.surfaces.end(), [&](const OverlaySurface& l) {
            return !(l.value < lo) && !(l.value > hi);  // NaN ranges hold every value
          });
          if (own->empty(cell) && !surface) continue;
          const double grow = 1 + (surface ? stepVoxels : 0.0);
          const std::int64_t idx[3] = {i, j, k};
          Bounds3 q;
          for (int a = 0; a < 3; ++a) {
            q.lo[a] = std::max(double(g.lowerFace(idx[a])), o.box.lo[a]);
            q.hi[a] = std::min(double(g.lowerFace(idx[a] + 1)), o.box.hi[a]);
          }
          boxes.push_back(cornerBounds(q, [&](Vec3 corner) { return toPrimary * (corner - o.offset); }, grow));
        }
  }
  f.empty.keepVisible(boxes);
}

void setClassification(FrameSetup& f, const Field& field, const RenderSettings& s) {
  const ValueRange range = field.volume->range();
  const TransferFunction& tf = field.transferFunction;
  if (s.mode == BlendMode::Composite) f.table = *tableOf(*field.volume, windowedTransferFunction(tf, s, range), s.stepMm);
  if (s.mode == BlendMode::Composite && s.preIntegrate) f.preint = PreIntegratedTable(f.table);
  f.windowLo = float(s.window.lo);
  f.windowScale = s.window.hi > s.window.lo ? float(1.0 / (s.window.hi - s.window.lo)) : 0.f;
  f.muZero = s.muZeroValue;
  f.muPerUnit = range.hi > f.muZero ? s.muPerMm / (range.hi - f.muZero) : 0.0;
  f.isoValue = float(s.isoValue);
  Vec3 ic = tf.colourPoints().empty() ? Vec3{1, 1, 1} : tf.colour(s.isoValue);
  f.isoColour = {float(ic.x), float(ic.y), float(ic.z)};
}

// The voxel cells of the table where they leave out more than the empty macrocells do, in at
// least kWorthIt of the volume's cells, else none: a vector's test costs a gather beside the four
// of its values, so cells that leave out little more than the macrocells are not worth testing
// (5 % is a margin, not a measured break-even), and a table with no transparent entry has nothing
// to leave out.
std::shared_ptr<const VoxelCells> voxelCellsWorthTesting(const EmptyCells& empty, const Volume& volume,
                                                         const TfTable& table, VoxelCellsWhen when) {
  constexpr double kWorthIt = 0.05;
  if (table.everyEntryVisible()) return nullptr;
  auto voxels = voxelCellsOf(volume, table, when);
  if (!voxels || voxels->emptyFraction() - empty.emptyFraction() < kWorthIt) return nullptr;
  return voxels;
}

// The macrocells the frame skips with (none if skipping is off or the mode cannot skip).
void setSkipping(FrameSetup& f, const Volume& volume, const RenderSettings& s, VoxelCellsWhen voxelCells) {
  if (!s.skipEmptySpace) return;
  switch (s.mode) {
    case BlendMode::Composite:
      f.empty = *emptyCellsOf(volume, s.macrocellSize, f.table, f.preint.enabled());  // a copy: keepVisible changes it
      keepOverlaysVisible(f, s, volume.grid());
      if (!f.preint.enabled()) f.voxelCells = voxelCellsWorthTesting(f.empty, volume, f.table, voxelCells);
      break;
    case BlendMode::Mip:
    case BlendMode::MinIp:
    case BlendMode::Iso: f.ranges = VolumeCache::macrocells(volume, s.macrocellSize); break;
    case BlendMode::Xray: {
      // Only cells at or below the value of zero attenuation skip, often none (the default zero
      // is the volume's minimum); walking cells for nothing costs about 6%, so walk only when a
      // twentieth of them or more can be skipped.
      auto cells = VolumeCache::macrocells(volume, s.macrocellSize);
      std::int64_t skippable = 0;
      for (std::int64_t c = 0; c < cells->cellCount(); ++c) skippable += double(cells->maxOf(c)) <= f.muZero;
      if (skippable * 20 >= cells->cellCount()) f.ranges = std::move(cells);
      break;
    }
    case BlendMode::Average: break;  // every sample counts
  }
}

}  // namespace

TransferFunction windowedTransferFunction(const TransferFunction& tf, const RenderSettings& s, ValueRange range) {
  if (s.mode != BlendMode::Composite || (s.window.lo == range.lo && s.window.hi == range.hi) ||
      !(range.hi > range.lo) || tf.colourPoints().empty())
    return tf;
  const double scale = (s.window.hi - s.window.lo) / (range.hi - range.lo);
  auto map = [&](double v) { return s.window.lo + (v - range.lo) * scale; };
  std::vector<ColourPoint> colour = tf.colourPoints();
  std::vector<OpacityPoint> opacity = tf.opacityPoints();
  for (ColourPoint& p : colour) p.value = map(p.value);
  for (OpacityPoint& p : opacity) p.value = map(p.value);
  TransferFunction out(std::move(colour), std::move(opacity), tf.unitLengthMm());
  out.name = tf.name;
  return out;
}

FrameSetup makeFrameSetup(const Scene& scene, const Camera& camera, const RenderSettings& s, ImageSize size,
                          VoxelCellsWhen voxelCells) {
  const Field& field = scene.primary();
  FrameSetup f;
  setCamera(f, camera, size);
  setGrid(f, field.volume->grid());
  setKeptRegion(f, s);
  f.stepMm = float(s.stepMm);
  f.ertTransmission = float(1.0 - s.ertAlpha);
  setShading(f, s);
  f.background = s.background;
  f.mode = s.mode;
  setClassification(f, field, s);
  f.gradientsWithValues = s.mode == BlendMode::Composite && f.shade && f.table.everyEntryVisible();
  setOverlays(f, scene, s);
  setSkipping(f, *field.volume, s, voxelCells);
  return f;
}

}  // namespace tilecast::detail
