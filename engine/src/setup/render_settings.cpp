#include "tilecast/render_settings.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "tilecast/parameters.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

const char* toString(BlendMode mode) {
  switch (mode) {
    case BlendMode::Composite: return "composite";
    case BlendMode::Mip: return "mip";
    case BlendMode::MinIp: return "minip";
    case BlendMode::Average: return "average";
    case BlendMode::Xray: return "xray";
    case BlendMode::Iso: return "iso";
  }
  return "?";
}

BlendMode parseBlendMode(std::string_view name) {
  for (BlendMode m : {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average, BlendMode::Xray,
                      BlendMode::Iso})
    if (name == toString(m)) return m;
  throw std::invalid_argument("unknown mode '" + std::string(name) +
                              "' (known: composite, mip, minip, average, xray, iso)");
}

const char* toString(DoseRendering::Style style) {
  switch (style) {
    case DoseRendering::Style::Colormap: return "colormap";
    case DoseRendering::Style::Isodose: return "isodose";
    case DoseRendering::Style::Surfaces: return "surfaces";
  }
  return "?";
}

DoseRendering::Style parseDoseStyle(std::string_view name) {
  for (DoseRendering::Style st :
       {DoseRendering::Style::Colormap, DoseRendering::Style::Isodose, DoseRendering::Style::Surfaces})
    if (name == toString(st)) return st;
  throw std::invalid_argument("unknown dose style '" + std::string(name) + "' (known: colormap, isodose, surfaces)");
}

const char* toString(DoseRendering::StructureStyle style) {
  return style == DoseRendering::StructureStyle::Outlines ? "outlines" : "surfaces";
}

DoseRendering::StructureStyle parseStructureStyle(std::string_view name) {
  for (auto st : {DoseRendering::StructureStyle::Surfaces, DoseRendering::StructureStyle::Outlines})
    if (name == toString(st)) return st;
  throw std::invalid_argument("unknown structure style '" + std::string(name) + "' (known: surfaces, outlines)");
}

std::span<const std::string_view> doseColourMapNames() {
  static constexpr std::string_view kNames[] = {"wash", "hot", "red"};
  return kNames;
}

std::string_view parseDoseColourMap(std::string_view name) {
  const auto names = doseColourMapNames();
  if (auto it = std::find(names.begin(), names.end(), name); it != names.end()) return *it;
  std::string known;
  for (std::string_view n : names) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown dose colour map '" + std::string(name) + "' (known: " + known + ")");
}

namespace {

std::string shortNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

void checkValues(const RenderSettings& s, ImageSize size) {
  if (size.width <= 0 || size.height <= 0 || size.width > kMaxImageSide ||
      size.height > kMaxImageSide)
    throw std::invalid_argument("size: " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                                " is outside 1.." + std::to_string(kMaxImageSide) + " a side");
  checkDoseAndRegion(s);
  if (!(s.stepMm >= 0) || !std::isfinite(s.stepMm)) throw std::invalid_argument("step: must be a number >= 0 (mm)");
  if (!std::isnan(s.ertAlpha) && !(s.ertAlpha > 0 && s.ertAlpha <= 1))
    throw std::invalid_argument("ert: early termination alpha must be in (0, 1] (or NaN: chosen for the quality)");
  if (!(s.qualityDb == 0 || (s.qualityDb >= 20 && s.qualityDb <= 80)))
    throw std::invalid_argument("quality: must be 0 (off) or in 20..80 dB");
  if (s.tileSize <= 0) throw std::invalid_argument("render: tile size must be positive");
  if (s.threads < 0) throw std::invalid_argument("render: thread count must not be negative");
  if (s.macrocellSize < 2 || s.macrocellSize > 64)
    throw std::invalid_argument("render: macrocell size must be in 2..64, got " + std::to_string(s.macrocellSize));
  if (!std::isfinite(s.isoValue)) throw std::invalid_argument("render: iso value must be finite");
  if (!(s.muPerMm >= 0) || !std::isfinite(s.muPerMm)) throw std::invalid_argument("render: mu must be a non-negative number");
}

// The fields after the first are drawn over it in composite mode only, sampled point by point.
void checkFields(const RenderSettings& s, const Scene& scene) {
  for (int i = 1; i < scene.size(); ++i) {
    const Field& field = scene.fields()[std::size_t(i)];
    const std::string name = "field '" + field.name + "'";
    if (s.mode != BlendMode::Composite)
      throw std::invalid_argument("mode: " + std::string(toString(s.mode)) + " projects one field; the scene's " +
                                  name + " is drawn in composite mode only (or leave it out of the scene)");
    if (s.preIntegrate)
      throw std::invalid_argument("preintegrate: not available for a scene of several fields (" + name + ")");
    if (field.kind == FieldKind::Dose && !(s.dose.prescriptionGy > 0) && !(field.volume->range().hi > 0))
      throw std::invalid_argument("prescription: the " + name + " holds no positive dose to draw against; give "
                                  "the prescription in Gy");
    if (field.kind == FieldKind::Labels)
      throw std::invalid_argument("render: " + name + " holds packed structure labels; give each structure as a "
                                  "field of kind structure (a 0/1 mask) to draw it");
    if (field.kind == FieldKind::Scalar &&
        (field.transferFunction.colourPoints().empty() || field.transferFunction.opacityPoints().empty()))
      throw std::invalid_argument("render: composite mode needs a transfer function (" + name + ")");
  }
}

// A step too small to render with: below kMinStepVoxels of a voxel, or one that would take more
// than the budget of samples per pixel across the volume. Whoever chose the step (a user, a
// client, the quality control) gets the same bound.
void checkStep(double stepMm, const Grid& grid) {
  const double minStepMm = kMinStepVoxels * minComponent(grid.spacingMm);
  if (stepMm < minStepMm)
    throw std::invalid_argument("step: " + shortNumber(stepMm) + " mm is below the smallest step for this volume, " +
                                shortNumber(minStepMm) + " mm (1/4096 of its smallest voxel spacing)");
  const double diagonalMm = 2 * grid.radiusMm();
  if (diagonalMm / stepMm > kMaxSamplesPerPixel)
    throw std::invalid_argument("step: " + shortNumber(stepMm) + " mm would take " + shortNumber(diagonalMm / stepMm) +
                                " samples per pixel across this volume, more than the budget of 2^18; the smallest "
                                "step for it is " + shortNumber(diagonalMm / kMaxSamplesPerPixel) + " mm");
}

}  // namespace

void checkDoseAndRegion(const RenderSettings& s) {
  const DoseRendering& d = s.dose;
  if (!(d.prescriptionGy >= 0) || !std::isfinite(d.prescriptionGy))
    throw std::invalid_argument("prescription: must be a dose >= 0 Gy (0: the dose field's maximum)");
  if (!(d.opacityPerMm >= 0 && d.opacityPerMm <= kMaxDoseOpacityPerMm))
    throw std::invalid_argument("doseOpacity: must be in 0..20 per mm");
  if (!(d.floorPercent >= 0 && d.floorPercent < 100)) throw std::invalid_argument("doseFloor: must be in 0..100 %");
  if (d.transferFunction.colourPoints().empty()) try {
      parseDoseColourMap(d.colourMap);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("doseTf: ") + e.what());
    }
  if (!(d.surfaceOpacity >= 0 && d.surfaceOpacity <= 1)) throw std::invalid_argument("surfaceOpacity: must be in 0..1");
  if (std::isinf(d.bodyValue)) throw std::invalid_argument("bodyValue: must be finite (or NaN: chosen for the data)");
  if (d.levelsPercent.empty() || d.levelsPercent.size() > std::size_t(kMaxIsodoseLevels))
    throw std::invalid_argument("isodose: 1 to " + std::to_string(kMaxIsodoseLevels) + " levels, got " +
                                std::to_string(d.levelsPercent.size()));
  for (std::size_t i = 0; i < d.levelsPercent.size(); ++i)
    if (!(d.levelsPercent[i] >= 1 && d.levelsPercent[i] <= 1000) ||
        (i > 0 && !(d.levelsPercent[i] > d.levelsPercent[i - 1])))
      throw std::invalid_argument("isodose: levels must be ascending percentages in 1..1000, got " +
                                  shortNumber(d.levelsPercent[i]) +
                                  (i > 0 ? " after " + shortNumber(d.levelsPercent[i - 1]) : std::string()));
  if (s.cropped) {
    for (int a = 0; a < 3; ++a)
      if (!(std::isfinite(s.crop.lo[a]) && std::isfinite(s.crop.hi[a]) && s.crop.lo[a] < s.crop.hi[a]))
        throw std::invalid_argument(std::string("crop: ") + "XYZ"[a] + "0 must be below " + "XYZ"[a] +
                                    "1 (finite bounds, " + "XYZ"[a] + "0 < " + "XYZ"[a] + "1, in mm), got " +
                                    shortNumber(s.crop.lo[a]) + " and " + shortNumber(s.crop.hi[a]));
  }
  if (s.clipPlanes.size() > std::size_t(kMaxClipPlanes))
    throw std::invalid_argument("clip: at most " + std::to_string(kMaxClipPlanes) + " planes, got " +
                                std::to_string(s.clipPlanes.size()));
  for (std::size_t i = 0; i < s.clipPlanes.size(); ++i) {
    const ClipPlane& c = s.clipPlanes[i];
    const std::string which = "clip: plane " + std::to_string(i + 1) + " ";
    if (!(std::isfinite(c.normal.x) && std::isfinite(c.normal.y) && std::isfinite(c.normal.z) &&
          std::isfinite(c.offsetMm)))
      throw std::invalid_argument(which + "must be finite numbers");
    if (!(length(c.normal) > 0)) throw std::invalid_argument(which + "has a zero normal (NX,NY,NZ)");
  }
}

double smallestStepMm(const Grid& grid) {
  return std::max(kMinStepVoxels * minComponent(grid.spacingMm), 2 * grid.radiusMm() / kMaxSamplesPerPixel);
}

RenderSettings resolveSettings(const RenderSettings& settings, const Scene& scene, ImageSize size) {
  checkValues(settings, size);
  scene.validate();
  const Field& field = scene.primary();
  checkFields(settings, scene);
  const TransferFunction& tf = field.transferFunction;
  if (settings.mode == BlendMode::Composite && (tf.colourPoints().empty() || tf.opacityPoints().empty()))
    throw std::invalid_argument("render: composite mode needs a transfer function (field '" + field.name + "')");

  RenderSettings s = settings;
  const Grid& grid = field.volume->grid();
  const ValueRange range = field.volume->range();
  if (s.qualityDb == 0) {  // no target: the fixed defaults
    if (s.stepMm == 0) s.stepMm = std::max(0.5 * minComponent(grid.spacingMm), smallestStepMm(grid));
    if (std::isnan(s.ertAlpha)) s.ertAlpha = 0.99;
  }
  if (s.stepMm != 0) checkStep(s.stepMm, grid);  // a chosen step is bounded where it is chosen
  if (!(s.window.hi > s.window.lo)) s.window = range;
  if (std::isnan(s.muZeroValue)) s.muZeroValue = range.lo;
  if (std::isnan(s.dose.bodyValue)) {
    const double skin = guessHuOffset(*field.volume) - 400;
    s.dose.bodyValue = skin > range.lo && skin < range.hi ? skin : range.lo + 0.05 * (range.hi - range.lo);
  }
  return s;
}

}  // namespace tilecast
