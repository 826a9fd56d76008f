#include "volume_info.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace tilecast::viewer {

namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& field) {
  throw std::runtime_error("histogram reply: field '" + field + "' is missing or malformed");
}

double finite(const json& j, const std::string& field) {
  if (!j.is_number() || !std::isfinite(j.get<double>())) bad(field);
  return j.get<double>();
}

Vec3 vec3(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3) bad(field);
  return {finite(j[0], field), finite(j[1], field), finite(j[2], field)};
}

Grid parseGrid(const json& g) {
  if (!g.is_object()) bad("grid");
  Grid grid;
  const json& dims = g.value("dims", json());
  if (!dims.is_array() || dims.size() != 3) bad("grid.dims");
  for (int a = 0; a < 3; ++a) {
    if (!dims[a].is_number_integer() || dims[a].get<std::int64_t>() < 1) bad("grid.dims");
    grid.dims[std::size_t(a)] = dims[a].get<std::int64_t>();
  }
  grid.spacingMm = vec3(g.value("spacingMm", json()), "grid.spacingMm");
  grid.originMm = vec3(g.value("originMm", json()), "grid.originMm");
  const json& d = g.value("direction", json());
  if (!d.is_array() || d.size() != 3) bad("grid.direction");
  for (int c = 0; c < 3; ++c) {
    const Vec3 col = vec3(d[c], "grid.direction");
    for (int r = 0; r < 3; ++r) grid.direction.m[r][c] = col[r];
  }
  if (!g.contains("patientSpace") || !g["patientSpace"].is_boolean()) bad("grid.patientSpace");
  grid.hasPatientSpace = g["patientSpace"].get<bool>();
  for (int a = 0; a < 3; ++a)
    if (!(grid.spacingMm[a] > 0)) bad("grid.spacingMm");
  return grid;
}

RenderSettings parseSettings(const json& p) {
  if (!p.is_object()) bad("params");
  RenderSettings s;
  try {
    s.mode = parseBlendMode(p.value("mode", std::string("composite")));
  } catch (const std::invalid_argument&) {
    bad("params.mode");
  }
  if (!p.contains("shade") || !p["shade"].is_boolean()) bad("params.shade");
  s.shade = p["shade"].get<bool>();
  const json& l = p.value("light", json());
  if (!l.is_array() || l.size() != 4) bad("params.light");
  s.lighting = {finite(l[0], "params.light"), finite(l[1], "params.light"), finite(l[2], "params.light"),
                finite(l[3], "params.light")};
  s.stepMm = finite(p.value("step", json(0)), "params.step");
  s.isoValue = finite(p.value("iso", json(0)), "params.iso");
  s.qualityDb = finite(p.value("quality", json(s.qualityDb)), "params.quality");
  // null: chosen for the quality target (RenderSettings' NaN, which JSON cannot spell).
  if (p.contains("ert")) s.ertAlpha = p["ert"].is_null() ? NAN : finite(p["ert"], "params.ert");
  if (p.contains("preintegrate") && p["preintegrate"].is_boolean()) s.preIntegrate = p["preintegrate"].get<bool>();
  // The dose's and structures' look (an older server sends none: the defaults).
  DoseRendering& d = s.dose;
  try {
    if (p.contains("doseStyle")) d.style = parseDoseStyle(p["doseStyle"].get<std::string>());
    if (p.contains("structureStyle")) d.structureStyle = parseStructureStyle(p["structureStyle"].get<std::string>());
    if (p.contains("doseTf") && p["doseTf"].is_string()) d.colourMap = p["doseTf"].get<std::string>();
    if (p.contains("isodose")) d.levelsPercent = p["isodose"].get<std::vector<double>>();
  } catch (const std::exception&) {
    bad("params.doseStyle, structureStyle, doseTf or isodose");
  }
  if (p.contains("prescription")) d.prescriptionGy = finite(p["prescription"], "params.prescription");
  if (p.contains("doseOpacity")) d.opacityPerMm = finite(p["doseOpacity"], "params.doseOpacity");
  if (p.contains("surfaceOpacity")) d.surfaceOpacity = finite(p["surfaceOpacity"], "params.surfaceOpacity");
  return s;
}

}  // namespace

VolumeInfo parseVolumeInfo(const json& r) {
  if (!r.is_object() || r.value("type", "") != "histogram") bad("type");
  VolumeInfo info;
  const json& range = r.value("range", json());
  if (!range.is_array() || range.size() != 2) bad("range");
  info.range = {finite(range[0], "range"), finite(range[1], "range")};
  const json& counts = r.value("counts", json());
  if (!counts.is_array() || counts.empty()) bad("counts");
  for (const json& c : counts) {
    if (!c.is_number_unsigned()) bad("counts");
    info.counts.push_back(c.get<std::uint64_t>());
  }
  info.huOffset = finite(r.value("huOffset", json(0)), "huOffset");
  if (r.contains("units") && r["units"].is_string()) info.units = r["units"].get<std::string>();
  info.grid = parseGrid(r.value("grid", json()));
  if (!r.contains("tf") || !r["tf"].is_object()) bad("tf");
  try {
    info.tf = parseTransferFunction(r["tf"].dump(), info.range, "histogram reply: tf");
  } catch (const TransferFunctionError& e) {
    throw std::runtime_error(e.what());
  }
  info.settings = parseSettings(r.value("params", json()));
  if (r.contains("fields")) {
    const json& fields = r["fields"];
    if (!fields.is_array()) bad("fields");
    for (const json& f : fields) {
      if (!f.is_object() || !f.contains("name") || !f["name"].is_string() || !f.contains("kind") ||
          !f["kind"].is_string())
        bad("fields");
      info.fields.push_back({f["name"].get<std::string>(), f["kind"].get<std::string>()});
    }
  }
  return info;
}

}  // namespace tilecast::viewer
