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

void readDoseAndCrop(const json& j, Session& s) {
  if (j.contains("dose")) {
    const json& d = j["dose"];
    if (!d.is_object()) bad("dose", "expected an object");
    s.dose.enabled = flag(d, "enabled", s.dose.enabled, "dose.");
    if (d.contains("style")) {
      if (!d["style"].is_string() || (d["style"] != "colour-wash" && d["style"] != "isodose"))
        bad("dose.style", "expected \"colour-wash\" or \"isodose\"");
      s.dose.style = d["style"].get<std::string>();
    }
    if (d.contains("isodosePercent")) {
      s.dose.isodosePercent.clear();
      for (const json& p : d["isodosePercent"]) {
        if (!p.is_number()) bad("dose.isodosePercent", "expected numbers");
        s.dose.isodosePercent.push_back(p.get<double>());
      }
    }
    s.dose.opacity = number(d, "opacity", s.dose.opacity, "dose.");
    s.dose.prescriptionGy = number(d, "prescriptionGy", s.dose.prescriptionGy, "dose.");
  }
  if (j.contains("crop")) {
    const json& c = j["crop"];
    if (!c.is_object()) bad("crop", "expected an object");
    s.crop.enabled = flag(c, "enabled", s.crop.enabled, "crop.");
    if (c.contains("lo")) s.crop.lo = vec3(c["lo"], "crop.lo");
    if (c.contains("hi")) s.crop.hi = vec3(c["hi"], "crop.hi");
  }
}

}  // namespace

json toJson(const Session& s) {
  json j = {{"version", Session::kVersion}, {"camera", toJson(s.camera)}, {"render", renderJson(s)}};
  if (s.tf) j["tf"] = s.tf->toJson();
  j["dose"] = {{"enabled", s.dose.enabled},
               {"style", s.dose.style},
               {"isodosePercent", s.dose.isodosePercent},
               {"opacity", s.dose.opacity},
               {"prescriptionGy", s.dose.prescriptionGy}};
  j["crop"] = {{"enabled", s.crop.enabled},
               {"lo", {s.crop.lo.x, s.crop.lo.y, s.crop.lo.z}},
               {"hi", {s.crop.hi.x, s.crop.hi.y, s.crop.hi.z}}};
  return j;
}

Session sessionFromJson(const json& j, ValueRange range) {
  if (!j.is_object()) throw SessionError("session: expected a JSON object");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != Session::kVersion)
    bad("version", "expected " + std::to_string(Session::kVersion));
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
  readDoseAndCrop(j, s);
  return s;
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
