// `tilecast dvh`: dose-volume statistics of structures (a bit mask, a label volume or an
// RTSTRUCT) in a dose volume, as a table, JSON or CSV, and a plot of the cumulative curves.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "dvh_plot.hpp"
#include "tilecast/frame_of_reference.hpp"
#include "tilecast/rasterize.hpp"
#include "tilecast/rt_struct.hpp"
#include "tilecast/dvh.hpp"

namespace tilecast::cli {

namespace {

struct DvhCommandOptions {
  std::string dose, structures, ct, names, v, plot;
  bool labels = false, json = false, csv = false, allowFrameMismatch = false, quiet = false;
};

std::vector<double> parseThresholds(const std::string& text) {
  std::vector<double> out;
  for (const std::string& item : splitList(text)) {
    char* end = nullptr;
    double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x) || x < 0)
      throw UsageError("--v: expected doses in Gy separated by commas, e.g. 20,50; got '" + text + "'");
    out.push_back(x);
  }
  return out;
}

// "20" for 20, "20.5" for 20.5: the x of the V<x>Gy keys.
std::string doseKey(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

void checkFrames(const std::vector<FrameOfReferenceItem>& items, bool allow) {
  bool anyKnown = false;
  for (const auto& i : items) anyKnown = anyKnown || !i.frameOfReferenceUid.empty();
  std::vector<std::string> warnings = checkSameFrameOfReference(items, allow);
  if (anyKnown)
    for (const std::string& w : warnings) std::fprintf(stderr, "tilecast dvh: %s\n", w.c_str());
}

// Structures as a mask volume plus how to read it; an RTSTRUCT is rasterised on the CT grid when
// one is given (finer, as contoured), else on the dose grid.
Volume structureVolume(const DvhCommandOptions& o, const Volume& dose, StructureMasks& masks) {
  std::vector<std::string> names = o.names.empty() ? std::vector<std::string>{} : splitList(o.names);
  if (!isRtStruct(o.structures)) {
    if (!o.ct.empty()) throw UsageError("--ct applies to RTSTRUCT structures only");
    Volume s = loadQuiet(o.structures, o.quiet);
    checkFrames({{"dose", dose.metadata.frameOfReferenceUid}, {"structures", s.metadata.frameOfReferenceUid}},
                o.allowFrameMismatch);
    masks.encoding = o.labels ? StructureEncoding::Labels : StructureEncoding::Bitmask;
    masks.names = names;
    return s;
  }
  if (o.labels) throw UsageError("--labels does not apply to an RTSTRUCT");
  StructureSet set = loadRtStruct(o.structures);
  std::vector<FrameOfReferenceItem> items{{"dose", dose.metadata.frameOfReferenceUid},
                                          {"structures", set.frameOfReferenceUid}};
  Grid grid = dose.grid();
  if (!o.ct.empty()) {
    Volume ct = loadQuiet(o.ct, o.quiet);
    items.push_back({"CT", ct.metadata.frameOfReferenceUid});
    checkFrames(items, o.allowFrameMismatch);
    checkGridsOverlap(dose.grid(), ct.grid());
    grid = ct.grid();
  } else {
    checkFrames(items, o.allowFrameMismatch);
  }
  std::vector<std::size_t> indices = findRois(set, names);
  Volume mask = rasterizeStructures(set, grid, indices);
  masks.encoding = StructureEncoding::Bitmask;
  if (indices.empty())
    for (std::size_t i = 0; i < set.rois.size(); ++i) indices.push_back(i);
  for (std::size_t i : indices) masks.names.push_back(set.rois[i].name);
  return mask;
}

nlohmann::json toJson(const StructureDvh& d) {
  nlohmann::json j = {{"name", d.name},        {"voxels", d.voxels},     {"volume_cc", d.volumeCc},
                      {"min_gy", d.minGy},     {"mean_gy", d.meanGy},    {"max_gy", d.maxGy},
                      {"D99_gy", d.d99Gy},     {"D98_gy", d.d98Gy},      {"D95_gy", d.d95Gy},
                      {"D50_gy", d.d50Gy},     {"D2_gy", d.d2Gy},        {"D1_gy", d.d1Gy},
                      {"D0.1cc_gy", d.d01ccGy}};
  for (const DoseThreshold& t : d.v) {
    j["V" + doseKey(t.doseGy) + "Gy_pct"] = t.percent;
    j["V" + doseKey(t.doseGy) + "Gy_cc"] = t.cc;
  }
  if (d.voxelsOutsideDose > 0) j["voxels_outside_dose"] = d.voxelsOutsideDose;
  return j;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

void printCsv(const std::vector<StructureDvh>& dvhs, const std::vector<double>& thresholds) {
  std::string header = "name,voxels,volume_cc,min_gy,mean_gy,max_gy,D99_gy,D98_gy,D95_gy,D50_gy,D2_gy,D1_gy,D0.1cc_gy";
  for (double x : thresholds) header += ",V" + doseKey(x) + "Gy_pct,V" + doseKey(x) + "Gy_cc";
  std::printf("%s\n", header.c_str());
  for (const StructureDvh& d : dvhs) {
    std::printf("%s,%lld,%.6g", csvField(d.name).c_str(), (long long)d.voxels, d.volumeCc);
    for (double x : {d.minGy, d.meanGy, d.maxGy, d.d99Gy, d.d98Gy, d.d95Gy, d.d50Gy, d.d2Gy, d.d1Gy, d.d01ccGy})
      std::printf(",%.6g", x);
    for (const DoseThreshold& t : d.v) std::printf(",%.6g,%.6g", t.percent, t.cc);
    std::printf("\n");
  }
}

void printTable(const std::vector<StructureDvh>& dvhs) {
  std::printf("%-16s %8s %9s %8s %8s %8s %8s %8s %8s %8s\n", "structure", "voxels", "cc", "min Gy", "mean Gy",
              "max Gy", "D98 Gy", "D50 Gy", "D2 Gy", "D0.1cc");
  for (const StructureDvh& d : dvhs)
    std::printf("%-16s %8lld %9.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f\n", d.name.c_str(), (long long)d.voxels,
                d.volumeCc, d.minGy, d.meanGy, d.maxGy, d.d98Gy, d.d50Gy, d.d2Gy, d.d01ccGy);
}

void run(const DvhCommandOptions& o) {
  if (o.json && o.csv) throw UsageError("--json and --csv exclude each other");
  DvhOptions options;
  if (!o.v.empty()) options.vGy = parseThresholds(o.v);
  Volume dose = loadQuiet(o.dose, o.quiet);
  const std::string& units = dose.metadata.units;
  if (!units.empty() && units != "Gy")
    std::fprintf(stderr, "tilecast dvh: the dose is in %s, not Gy; the *_gy values are in %s\n", units.c_str(),
                 units.c_str());
  StructureMasks masks;
  Volume structures = structureVolume(o, dose, masks);
  if (dose.grid().hasPatientSpace && structures.grid().hasPatientSpace)
    checkGridsOverlap(dose.grid(), structures.grid(), "dose", "structure");
  std::vector<StructureDvh> dvhs = computeDvh(dose, structures, masks, options);
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const StructureDvh& d : dvhs) list.push_back(toJson(d));
    std::cout << nlohmann::json{{"structures", list}}.dump(2) << "\n";
  } else if (o.csv) {
    printCsv(dvhs, options.vGy);
  } else {
    printTable(dvhs);
  }
  if (!o.plot.empty()) writeDvhPlot(dvhs, o.plot);
}

}  // namespace

void addDvhCommand(CLI::App& app) {
  auto o = std::make_shared<DvhCommandOptions>();
  CLI::App* cmd = app.add_subcommand("dvh", "Dose-volume histogram statistics of structures in a dose volume");
  cmd->add_option("--dose", o->dose, "Dose volume in Gy (RTDOSE .dcm, .nrrd, .nii, ...)")->required();
  cmd->add_option("--structures", o->structures,
                  "Structures: a bit-mask volume (bit i = structure i), a label volume with --labels, or an "
                  "RTSTRUCT (rasterised on the --ct grid if given, else on the dose grid)")
      ->required();
  cmd->add_option("--names", o->names,
                  "Comma-separated names: of bits 0, 1, ... (bit mask), of labels 1, 2, ... (--labels), or the "
                  "ROIs of an RTSTRUCT to use, at most 16");
  cmd->add_flag("--labels", o->labels, "The structure volume holds labels (value v > 0 = structure v)");
  cmd->add_option("--ct", o->ct, "CT whose grid an RTSTRUCT is rasterised on");
  cmd->add_option("--v", o->v, "Doses x in Gy for V_x (percent and cc receiving at least x), e.g. 20,50");
  cmd->add_flag("--json", o->json, "Write {\"structures\": [...]} as JSON");
  cmd->add_flag("--csv", o->csv, "Write one CSV row per structure");
  cmd->add_option("--plot", o->plot, "Write the cumulative DVH curves to this PNG");
  cmd->add_flag("--allow-frame-mismatch", o->allowFrameMismatch,
                "Combine objects whose FrameOfReferenceUIDs differ (you vouch that their spaces agree)");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
