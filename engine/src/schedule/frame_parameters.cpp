#include "tilecast/frame_parameters.hpp"

#include <algorithm>
#include <initializer_list>
#include <string>
#include <string_view>

namespace tilecast {

namespace {

// The first of `names` that `given` holds, or nullptr.
const char* firstOf(const ParameterSet& given, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (given.has(n)) return n;
  return nullptr;
}

double number(const ParameterSet& given, const char* name) { return given.get(name).numbers.at(0); }
Vec3 vec3(const ParameterSet& given, const char* name) {
  const auto& v = given.get(name).numbers;
  return {v.at(0), v.at(1), v.at(2)};
}

void applySettings(const ParameterSet& given, RenderSettings& s) {
  if (given.has("mode")) s.mode = parseBlendMode(given.get("mode").text);
  if (given.has("iso")) s.isoValue = number(given, "iso");
  if (given.has("step")) s.stepMm = number(given, "step");
  if (given.has("quality")) {
    s.qualityDb = number(given, "quality");
    if (s.qualityDb > 0 && s.qualityDb < 20)
      throw ParameterError("quality", "must be 0 (no target) or in 20..80 dB, got " + std::to_string(s.qualityDb));
  }
  if (given.has("shade")) s.shade = given.get("shade").flag;
  if (given.has("light")) {
    const auto& l = given.get("light").numbers;
    for (int i = 0; i < 3; ++i)
      if (l.at(std::size_t(i)) > 1)
        throw ParameterError("light", "ambient, diffuse and specular must each be in 0..1, got " +
                                          std::to_string(l.at(std::size_t(i))));
    s.lighting = {l.at(0), l.at(1), l.at(2), l.at(3)};
  }
  if (given.has("ert")) s.ertAlpha = number(given, "ert");  // NaN (auto): chosen for the quality
  if (given.has("preintegrate")) s.preIntegrate = given.get("preintegrate").flag;
  if (given.has("skip")) s.skipEmptySpace = given.get("skip").flag;
  if (given.has("macrocell")) s.macrocellSize = int(number(given, "macrocell"));
  if (given.has("background")) s.background = vec3(given, "background");
  if (given.has("window")) {
    const auto& w = given.get("window").numbers;
    if (!(w.at(0) < w.at(1))) throw ParameterError("window", "LO must be below HI");
    s.window = {w.at(0), w.at(1)};
  }
  if (given.has("mu")) s.muPerMm = number(given, "mu");
  if (given.has("muZero")) s.muZeroValue = number(given, "muZero");
  if (given.has("doseStyle")) s.dose.style = parseDoseStyle(given.get("doseStyle").text);
  if (given.has("prescription")) s.dose.prescriptionGy = number(given, "prescription");
  if (given.has("doseOpacity")) s.dose.opacityPerMm = number(given, "doseOpacity");
  if (given.has("doseFloor")) s.dose.floorPercent = number(given, "doseFloor");
  if (given.has("surfaceOpacity")) s.dose.surfaceOpacity = number(given, "surfaceOpacity");
  if (given.has("doseInBody")) s.dose.insideBody = given.get("doseInBody").flag;
  if (given.has("bodyValue")) s.dose.bodyValue = number(given, "bodyValue");  // NaN: auto
  if (given.has("isodose")) s.dose.levelsPercent = given.get("isodose").numbers;
  if (given.has("doseTf")) {
    const ParameterValue& v = given.get("doseTf");
    s.dose.colourMap = v.json ? "wash" : v.text;
    s.dose.transferFunction = {};
    if (v.json) {
      try {  // values in % of the prescription; "relative" ones are fractions of it
        s.dose.transferFunction = parseTransferFunction(v.text, {0, 100}, v.source.empty() ? "doseTf" : v.source);
      } catch (const TransferFunctionError& e) {
        throw ParameterError("doseTf", e.what());
      }
    }
  }
  if (given.has("structureStyle")) s.dose.structureStyle = parseStructureStyle(given.get("structureStyle").text);
  if (given.has("crop")) {
    const auto& c = given.get("crop").numbers;  // X0,X1,Y0,Y1,Z0,Z1, or none
    s.cropped = !c.empty();
    for (std::size_t a = 0; a < c.size() / 2; ++a) s.crop.lo[int(a)] = c[2 * a], s.crop.hi[int(a)] = c[2 * a + 1];
  }
  if (given.has("clip")) {
    const auto& c = given.get("clip").numbers;  // NX,NY,NZ,D per plane
    s.clipPlanes.clear();
    for (std::size_t i = 0; i + 3 < c.size(); i += 4) s.clipPlanes.push_back({{c[i], c[i + 1], c[i + 2]}, c[i + 3]});
  }
  // Levels in order, boxes with extent, planes with a normal: the engine's own checks.
  checkDoseAndRegion(s);
}

void applyFrame(const ParameterSet& given, FrameParameters& p) {
  if (given.has("size")) {
    const auto& v = given.get("size").numbers;
    p.size = {int(v.at(0)), int(v.at(1))};
  }
  const bool levels = given.has("levels"), tile = given.has("tile");
  try {
    if (levels && tile) {
      Refinement r{int(number(given, "levels")), int(number(given, "tile"))};
      r.validate();
      p.refinement = r;
    } else if (levels) {
      p.refinement = Refinement::fromLevels(int(number(given, "levels")));
    } else if (tile) {
      p.refinement = Refinement::fromTileSize(int(number(given, "tile")));
    }
  } catch (const std::invalid_argument& e) {
    throw ParameterError(tile ? "tile" : "levels", e.what());
  }
  if (given.has("scheduler")) p.scheduler = parseScheduler(given.get("scheduler").text);
  if (given.has("layout")) p.layout = given.get("layout").text == "blocked" ? VoxelLayout::Blocked : VoxelLayout::Linear;
  if (given.has("blockSize")) p.blockSize = int(number(given, "blockSize"));
}

void applyView(const ParameterSet& given, ViewParameters& v) {
  const char* orbit = firstOf(given, {"azimuth", "elevation", "zoom"});
  const char* look = firstOf(given, {"eye", "lookAt", "up"});
  if (orbit && look)
    throw ParameterError(orbit, std::string("conflicts with ") + look +
                                    ": the camera is an orbit (azimuth, elevation, zoom) or a look-at camera "
                                    "(eye, lookAt, up), not both");
  if (look) {
    // A camera that is an orbit so far needs both points; a look-at camera keeps those not given.
    if (!v.lookAt && !(given.has("eye") && given.has("lookAt")))
      throw ParameterError(look, "a look-at camera needs eye and lookAt (up is optional)");
    v.lookAt = true;
    if (given.has("eye")) v.eye = vec3(given, "eye");
    if (given.has("lookAt")) v.lookAtPoint = vec3(given, "lookAt");
    if (given.has("up")) v.up = vec3(given, "up");
  }
  if (orbit) {
    v.lookAt = false;
    if (given.has("azimuth")) v.azimuthDeg = number(given, "azimuth");
    if (given.has("elevation")) v.elevationDeg = number(given, "elevation");
    if (given.has("zoom")) v.zoom = number(given, "zoom");
  }
  if (given.has("ortho")) v.ortho = given.get("ortho").flag;
  if (given.has("fov")) v.fovDeg = number(given, "fov");
  if (given.has("fov") && v.ortho && !v.lookAt)
    throw ParameterError("fov", "has no meaning for an orthographic orbit camera (zoom sets the view's size)");
}

void applyTransferFunction(const ParameterSet& given, TransferFunctionChoice& tf) {
  if (given.has("tf")) {
    const ParameterValue& v = given.get("tf");
    tf.kind = v.json ? TransferFunctionChoice::Kind::Json : TransferFunctionChoice::Kind::Preset;
    tf.preset = v.json ? "" : v.text;
    tf.json = v.json ? v.text : "";
    tf.source = v.source;
  }
  if (given.has("huOffset")) {
    if (tf.kind == TransferFunctionChoice::Kind::Json)
      throw ParameterError("huOffset", "moves the CT presets only, not a transfer function given as JSON");
    // An offset without a preset moves the preset chosen for the volume (auto).
    if (tf.kind == TransferFunctionChoice::Kind::Scene) {
      tf.kind = TransferFunctionChoice::Kind::Preset;
      tf.preset = "auto";
    }
    tf.huOffset = number(given, "huOffset");
  }
}

}  // namespace

void applyParameters(const ParameterSet& given, FrameParameters& state) {
  FrameParameters next = state;
  applySettings(given, next.settings);
  if (given.has("iso")) next.isoFromData = false;
  applyFrame(given, next);
  applyView(given, next.view);
  applyTransferFunction(given, next.tf);
  const BlendMode mode = next.settings.mode;
  for (const std::string& name : given.names()) {
    const ParameterDescription* p = findParameter(name);
    if (p && !(p->modes & modeBit(mode)))
      throw ParameterError(name, std::string("has no meaning in mode ") + toString(mode) + " (it is used in " +
                                     modeNames(p->modes) + ")");
  }
  if (given.has("blockSize") && next.layout != VoxelLayout::Blocked)
    throw ParameterError("blockSize", "has no meaning with the linear layout (give layout blocked)");
  if (given.has("bodyValue") && !next.settings.dose.insideBody)
    throw ParameterError("bodyValue", "has no meaning with doseInBody off");
  if (given.has("isodose") && next.settings.dose.style == DoseRendering::Style::Colormap)
    throw ParameterError("isodose", "has no meaning for the colormap style (it applies to isodose and surfaces)");
  for (const char* name : {"doseFloor", "doseTf"})
    if (given.has(name) && next.settings.dose.style != DoseRendering::Style::Colormap)
      throw ParameterError(name, std::string("has no meaning for the ") + toString(next.settings.dose.style) +
                                     " style (it applies to the colormap style: give doseStyle colormap)");
  if (!next.settings.dose.transferFunction.colourPoints().empty())
    for (const char* name : {"doseFloor", "doseOpacity"})
      if (given.has(name))
        throw ParameterError(name, "has no meaning with a dose transfer function (doseTf): its own points set "
                                   "where and how densely the dose is drawn");
  if (given.has("macrocell") && !next.settings.skipEmptySpace)
    throw ParameterError("macrocell", "has no meaning with skip off");
  next.lastGiven = given.names();
  state = next;
}

TransferFunction makeTransferFunction(const TransferFunctionChoice& choice, const Field& field) {
  const Volume& volume = *field.volume;
  try {
    switch (choice.kind) {
      case TransferFunctionChoice::Kind::Scene:
        if (!field.transferFunction.colourPoints().empty()) return field.transferFunction;
        return defaultTransferFunction(volume);
      case TransferFunctionChoice::Kind::Json:
        return parseTransferFunction(choice.json, volume.range(), choice.source.empty() ? "tf" : choice.source);
      case TransferFunctionChoice::Kind::Preset: break;
    }
    const double huOffset = std::isnan(choice.huOffset) ? guessHuOffset(volume) : choice.huOffset;
    if (choice.preset == "auto") {
      TransferFunction tf = defaultTransferFunction(volume);
      return tf.name.rfind("ct-", 0) == 0 ? presetTransferFunction(tf.name, volume.range(), huOffset) : tf;
    }
    return presetTransferFunction(choice.preset, volume.range(), huOffset);
  } catch (const TransferFunctionError& e) {
    throw ParameterError("tf", e.what());
  }
}

Camera makeCamera(const ViewParameters& v, const Grid& grid) {
  const Projection projection = v.ortho ? Projection::Orthographic : Projection::Perspective;
  try {
    if (!v.lookAt) return Camera::orbit(grid, v.azimuthDeg, v.elevationDeg, v.zoom, projection, v.fovDeg);
  } catch (const std::invalid_argument& e) {
    throw ParameterError("zoom", e.what());
  }
  const Vec3 up = v.up.x == 0 && v.up.y == 0 && v.up.z == 0 ? grid.upDirection() : v.up;
  try {
    return Camera::lookAtCamera(v.eye, v.lookAtPoint, up, projection, v.fovDeg);
  } catch (const std::invalid_argument& e) {
    // The only ways a look-at camera fails: the two points coincide, or up lies along the view.
    const std::string what = e.what();
    throw ParameterError(what.find("up") != std::string::npos ? "up" : "eye", what);
  }
}

namespace {

// Dose parameters given where there is no dose to draw, a surface opacity where no surface is
// drawn, a structure style without structures. Only the names given last count (lastGiven).
void checkSceneParameters(const FrameParameters& p, const Scene& scene) {
  const auto given = [&](std::string_view name) {
    return std::find(p.lastGiven.begin(), p.lastGiven.end(), name) != p.lastGiven.end();
  };
  const DoseRendering& d = p.settings.dose;
  bool dose = false, surfaces = false, structures = false;
  for (const Field& f : scene.fields()) {
    dose = dose || f.kind == FieldKind::Dose;
    structures = structures || f.kind == FieldKind::Structure;
    surfaces = surfaces ||
               (f.kind == FieldKind::Structure && d.structureStyle == DoseRendering::StructureStyle::Surfaces) ||
               (f.kind == FieldKind::Dose && d.style == DoseRendering::Style::Surfaces);
  }
  if (given("surfaceOpacity") && !surfaces)
    throw ParameterError("surfaceOpacity", "has no meaning: the scene has no structure drawn as a surface and the "
                                           "dose style is not surfaces");
  if (given("structureStyle") && !structures)
    throw ParameterError("structureStyle", "has no meaning: the scene has no structure");
  if (dose) return;
  for (const char* name :
       {"doseStyle", "prescription", "doseOpacity", "doseFloor", "isodose", "doseTf", "doseInBody", "bodyValue"})
    if (given(name)) throw ParameterError(name, "has no meaning: the scene has no dose field");
}

}  // namespace

FrameRequest makeFrameRequest(const FrameParameters& p, const Scene& scene) {
  if (scene.empty()) throw ParameterError("scene", "has no field to render");
  checkSceneParameters(p, scene);
  FrameRequest r;
  r.scene = scene;
  Field& field = r.scene.primary();
  field.transferFunction = makeTransferFunction(p.tf, field);
  r.camera = makeCamera(p.view, field.volume->grid());
  r.settings = p.settings;
  if (p.isoFromData)
    r.settings.isoValue = 0.5 * (field.volume->range().lo + field.volume->range().hi);
  r.size = p.size;
  r.refinement = p.refinement;
  r.scheduler = p.scheduler;
  r.layout = p.layout;
  r.blockSize = p.blockSize;
  return r;
}

}  // namespace tilecast
