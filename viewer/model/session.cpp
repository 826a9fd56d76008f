#include "session.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace tilecast::viewer {

namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw SessionError("session: field '" + field + "': " + why);
}

double number(const json& j, const char* key, double fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>())) bad(where + key, "expected a finite number");
  return j[key].get<double>();
}

bool flag(const json& j, const char* key, bool fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_boolean()) bad(where + key, "expected true or false");
  return j[key].get<bool>();
}

Vec3 vec3(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    bad(field, "expected [x, y, z]");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

json renderJson(const Session& s) {
  const Lighting& l = s.settings.lighting;
  return {{"mode", toString(s.settings.mode)},
          {"shade", s.settings.shade},
          {"light", {l.ambient, l.diffuse, l.specular, l.shininess}},
          {"quality", s.settings.qualityDb},
          {"stepMm", s.settings.stepMm},
          {"iso", s.settings.isoValue},
          {"preintegrate", s.settings.preIntegrate},
          {"size", {s.width, s.height}}};
}

void readRender(const json& r, Session& s) {
  if (!r.is_object()) bad("render", "expected an object");
  if (r.contains("mode")) {
    if (!r["mode"].is_string()) bad("render.mode", "expected a string");
    try {
      s.settings.mode = parseBlendMode(r["mode"].get<std::string>());
    } catch (const std::invalid_argument& e) {
      bad("render.mode", e.what());
    }
  }
  s.settings.shade = flag(r, "shade", s.settings.shade, "render.");
  if (r.contains("light")) {
    const json& l = r["light"];
    if (!l.is_array() || l.size() != 4 || !std::all_of(l.begin(), l.end(), [](const json& x) { return x.is_number(); }))
      bad("render.light", "expected [ambient, diffuse, specular, shininess]");
    s.settings.lighting = {l[0].get<double>(), l[1].get<double>(), l[2].get<double>(), l[3].get<double>()};
  }
  s.settings.qualityDb = number(r, "quality", s.settings.qualityDb, "render.");
  s.settings.stepMm = number(r, "stepMm", s.settings.stepMm, "render.");
  s.settings.isoValue = number(r, "iso", s.settings.isoValue, "render.");
  s.settings.preIntegrate = flag(r, "preintegrate", s.settings.preIntegrate, "render.");
  if (r.contains("size")) {
    const json& z = r["size"];
    if (!z.is_array() || z.size() != 2 || !z[0].is_number_integer() || !z[1].is_number_integer() ||
        z[0].get<int>() < 0 || z[1].get<int>() < 0 || z[0].get<int>() > 16384 || z[1].get<int>() > 16384)
      bad("render.size", "expected [width, height], 0 for the server's own");
    s.width = z[0].get<int>();
    s.height = z[1].get<int>();
  }
}

// A name that the engine's `parse` takes (its error lists the names it knows), kept as given.
template <class Parse>
std::string named(const json& j, const char* key, const std::string& fallback, const std::string& where, Parse parse) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_string()) bad(where + key, "expected a string");
  const std::string name = j[key].get<std::string>();
  try {
    parse(name);
  } catch (const std::invalid_argument& e) {
    bad(where + key, e.what());
  }
  return name;
}

void readDoseAndCrop(const json& j, int version, Session& s) {
  if (j.contains("dose")) {
    const json& d = j["dose"];
    if (!d.is_object()) bad("dose", "expected an object");
    DoseDisplay& o = s.dose;
    o.enabled = flag(d, "enabled", o.enabled, "dose.");
    if (version == 1) {  // "colour-wash" or "isodose"
      o.style = named(d, "style", o.style, "dose.", [](const std::string& name) {
        if (name != "colour-wash" && name != "isodose")
          throw std::invalid_argument("expected \"colour-wash\" or \"isodose\" (version 1)");
      });
      if (o.style == "colour-wash") o.style = "colormap";
    } else {
      o.style = named(d, "style", o.style, "dose.", parseDoseStyle);
      o.colourMap = named(d, "colourMap", o.colourMap, "dose.", parseDoseColourMap);
      o.structureStyle = named(d, "structureStyle", o.structureStyle, "dose.", parseStructureStyle);
      o.opacityPerMm = number(d, "opacityPerMm", o.opacityPerMm, "dose.");
      o.surfaceOpacity = number(d, "surfaceOpacity", o.surfaceOpacity, "dose.");
      if (!(o.opacityPerMm >= 0 && o.opacityPerMm <= kMaxDoseOpacityPerMm))
        bad("dose.opacityPerMm", "expected 0..20 per mm");
      if (!(o.surfaceOpacity >= 0 && o.surfaceOpacity <= 1)) bad("dose.surfaceOpacity", "expected 0..1");
    }
    if (d.contains("isodosePercent")) {
      const json& levels = d["isodosePercent"];
      if (!levels.is_array() || levels.empty() || levels.size() > std::size_t(kMaxIsodoseLevels))
        bad("dose.isodosePercent", "expected 1 to " + std::to_string(kMaxIsodoseLevels) + " percentages");
      o.isodosePercent.clear();
      for (const json& p : levels) {
        if (!p.is_number() || !(p.get<double>() >= 1 && p.get<double>() <= 1000))
          bad("dose.isodosePercent", "expected percentages in 1..1000");
        o.isodosePercent.push_back(p.get<double>());
      }
      std::sort(o.isodosePercent.begin(), o.isodosePercent.end());
      o.isodosePercent.erase(std::unique(o.isodosePercent.begin(), o.isodosePercent.end()), o.isodosePercent.end());
    }
    o.prescriptionGy = number(d, "prescriptionGy", o.prescriptionGy, "dose.");
    if (!(o.prescriptionGy >= 0 && o.prescriptionGy <= 1e4)) bad("dose.prescriptionGy", "expected 0..10000 Gy");
  }
  if (j.contains("crop")) {
    const json& c = j["crop"];
    if (!c.is_object()) bad("crop", "expected an object");
    s.crop.enabled = flag(c, "enabled", s.crop.enabled, "crop.");
    if (c.contains("lo")) s.crop.lo = vec3(c["lo"], "crop.lo");
    if (c.contains("hi")) s.crop.hi = vec3(c["hi"], "crop.hi");
    for (int a = 0; a < 3; ++a)
      if (!(s.crop.lo[a] >= 0 && s.crop.lo[a] < s.crop.hi[a] && s.crop.hi[a] <= 1))
        bad("crop", "expected 0 <= lo < hi <= 1 on every axis");
  }
}

}  // namespace

json toJson(const Session& s) {
  json j = {{"version", Session::kVersion}, {"camera", toJson(s.camera)}, {"render", renderJson(s)}};
  if (s.tf) j["tf"] = s.tf->toJson();
  const DoseDisplay& d = s.dose;
  j["dose"] = {{"enabled", d.enabled},
               {"style", d.style},
               {"colourMap", d.colourMap},
               {"isodosePercent", d.isodosePercent},
               {"opacityPerMm", d.opacityPerMm},
               {"prescriptionGy", d.prescriptionGy},
               {"surfaceOpacity", d.surfaceOpacity},
               {"structureStyle", d.structureStyle}};
  j["crop"] = {{"enabled", s.crop.enabled},
               {"lo", {s.crop.lo.x, s.crop.lo.y, s.crop.lo.z}},
               {"hi", {s.crop.hi.x, s.crop.hi.y, s.crop.hi.z}}};
  return j;
}

Session sessionFromJson(const json& j, ValueRange range) {
  if (!j.is_object()) throw SessionError("session: expected a JSON object");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() < 1 ||
      j["version"].get<int>() > Session::kVersion)
    bad("version", "expected 1 to " + std::to_string(Session::kVersion));
  const int version = j["version"].get<int>();
  Session s;
  try {
    if (j.contains("camera")) s.camera = orbitViewFromJson(j["camera"]);
  } catch (const std::invalid_argument& e) {
    throw SessionError(std::string("session: ") + e.what());
  }
  if (j.contains("tf")) {
    try {
      s.tf = EditableTf::fromJson(j["tf"], range);
    } catch (const TransferFunctionError& e) {
      throw SessionError(std::string("session: ") + e.what());
    }
  }
  if (j.contains("render")) readRender(j["render"], s);
  readDoseAndCrop(j, version, s);
  return s;
}

DoseDisplay doseDisplayOf(const DoseRendering& d) {
  DoseDisplay o;
  o.style = toString(d.style);
  o.colourMap = d.colourMap;
  o.isodosePercent = d.levelsPercent;
  o.opacityPerMm = d.opacityPerMm;
  o.enabled = d.opacityPerMm > 0 || d.style == DoseRendering::Style::Surfaces;
  if (!o.enabled) o.opacityPerMm = DoseDisplay{}.opacityPerMm;  // shown again at the default
  o.prescriptionGy = d.prescriptionGy;
  o.surfaceOpacity = d.surfaceOpacity;
  o.structureStyle = toString(d.structureStyle);
  return o;
}

json doseParams(const DoseDisplay& d, bool hasDose, bool hasStructures) {
  json p = json::object();
  const bool doseSurfaces = hasDose && d.style == "surfaces";
  const bool structureSurfaces = hasStructures && d.structureStyle == "surfaces";
  if (hasDose) {
    p["doseStyle"] = d.style;
    p["prescription"] = d.prescriptionGy;
    if (d.style != "surfaces") p["doseOpacity"] = d.enabled ? d.opacityPerMm : 0.0;
    if (d.style != "colormap") p["isodose"] = d.isodosePercent;
    if (d.style == "colormap") p["doseTf"] = d.colourMap;
  }
  if (hasStructures) p["structureStyle"] = d.structureStyle;
  if (doseSurfaces || structureSurfaces) p["surfaceOpacity"] = d.surfaceOpacity;
  return p;
}

json cropParams(const CropBox& crop, const Grid& grid) {
  json planes = json::array();
  if (!crop.enabled) return {{"clip", planes}};
  // Fraction f of axis a is voxel coordinate −½ + f·n: 0 and 1 are the volume's outer faces.
  auto voxelAt = [&](Vec3 f) {
    Vec3 v;
    for (int a = 0; a < 3; ++a) v[a] = -0.5 + f[a] * double(grid.dims[std::size_t(a)]);
    return grid.worldFromVoxel(v);
  };
  // The faces of constant voxel coordinate a are normal to row a of voxelFromWorld (the voxel
  // axes need not be orthogonal).
  const Mat3 voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  for (int a = 0; a < 3; ++a) {
    const Vec3 n = normalize(Vec3{voxelFromWorld.m[a][0], voxelFromWorld.m[a][1], voxelFromWorld.m[a][2]});
    const double lo = dot(n, voxelAt(crop.lo)), hi = dot(n, voxelAt(crop.hi));
    planes.push_back({n.x, n.y, n.z, lo});
    planes.push_back({-n.x, -n.y, -n.z, -hi});
  }
  return {{"clip", planes}};
}

void saveSession(const Session& s, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << toJson(s).dump(2) << "\n";
  if (!out) throw SessionError("session: cannot write " + file.string());
}

Session loadSession(const std::filesystem::path& file, ValueRange range) {
  std::ifstream in(file);
  if (!in) throw SessionError("session: cannot read " + file.string());
  std::stringstream text;
  text << in.rdbuf();
  json j = json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) throw SessionError("session: " + file.string() + " is not valid JSON");
  try {
    return sessionFromJson(j, range);
  } catch (const SessionError& e) {
    throw SessionError(file.string() + ": " + e.what());
  }
}

}  // namespace tilecast::viewer
