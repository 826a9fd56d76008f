// `tilecast info`: what a volume is, and how its values are distributed; as text or JSON.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"

namespace tilecast::cli {

namespace {

struct InfoOptions {
  InputOptions input;
  int bins = 16;
  bool quiet = false;
  bool json = false;
};

nlohmann::json vec(Vec3 v) { return {v.x, v.y, v.z}; }

nlohmann::json toJson(const Volume& v, const ValueHistogram& h) {
  const Grid& g = v.grid();
  nlohmann::json j;
  j["file"] = v.name;
  j["dims"] = {g.dims[0], g.dims[1], g.dims[2]};
  j["spacing"] = vec(g.spacingMm);
  j["origin"] = vec(g.originMm);
  // Columns, not rows: element j is the world (LPS) direction of voxel axis j.
  j["direction"] = {vec(g.direction.column(0)), vec(g.direction.column(1)), vec(g.direction.column(2))};
  j["patient_space"] = g.hasPatientSpace;
  j["type"] = std::string(toString(v.type()));
  j["range"] = {v.range().lo, v.range().hi};
  const VolumeMetadata& m = v.metadata;
  if (!m.modality.empty()) j["modality"] = m.modality;
  if (!m.seriesUid.empty()) j["series_uid"] = m.seriesUid;
  if (!m.frameOfReferenceUid.empty()) j["frame_of_reference_uid"] = m.frameOfReferenceUid;
  if (!m.units.empty()) j["units"] = m.units;
  if (!m.notes.empty()) j["notes"] = m.notes;
  j["histogram"] = {{"lo", v.range().lo}, {"hi", v.range().hi}, {"counts", h.counts}, {"non_finite", h.nonFinite}};
  return j;
}

void printText(const Volume& v, const ValueHistogram& hist) {
  const Grid& g = v.grid();
  ValueRange r = v.range();
  std::printf("file:       %s\n", v.name.c_str());
  std::printf("dims:       %lld x %lld x %lld (%lld voxels)\n", (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], (long long)g.voxelCount());
  std::printf("type:       %s\n", std::string(toString(v.type())).c_str());
  std::printf("spacing:    %g %g %g mm\n", g.spacingMm.x, g.spacingMm.y, g.spacingMm.z);
  std::printf("origin:     %g %g %g mm\n", g.originMm.x, g.originMm.y, g.originMm.z);
  for (int j = 0; j < 3; ++j) {
    Vec3 c = g.direction.column(j);
    std::printf("%s %+.6f %+.6f %+.6f\n", j == 0 ? "direction: " : "           ", c.x, c.y, c.z);
  }
  std::printf("space:      %s\n", g.hasPatientSpace ? "patient (LPS)" : "none (image stack: slice 0 at the top)");
  Vec3 ext = hadamard(g.voxelBounds().extent(), g.spacingMm);
  std::printf("extent:     %g x %g x %g mm\n", ext.x, ext.y, ext.z);
  std::printf("range:      %g .. %g\n", r.lo, r.hi);
  const VolumeMetadata& m = v.metadata;
  if (!m.modality.empty()) std::printf("modality:   %s\n", m.modality.c_str());
  if (!m.seriesUid.empty()) std::printf("series:     %s\n", m.seriesUid.c_str());
  if (!m.frameOfReferenceUid.empty()) std::printf("frame of reference: %s\n", m.frameOfReferenceUid.c_str());
  if (!m.units.empty()) std::printf("units:      %s\n", m.units.c_str());
  for (const std::string& note : m.notes) std::printf("note:       %s\n", note.c_str());
  if (hist.nonFinite) std::printf("non-finite: %llu voxels (NaN or Inf)\n", (unsigned long long)hist.nonFinite);
  std::uint64_t peak = *std::max_element(hist.counts.begin(), hist.counts.end());
  std::printf("histogram (log scale):\n");
  int bins = int(hist.counts.size());
  double width = (r.hi - r.lo) / bins;
  for (int b = 0; b < bins; ++b) {
    std::uint64_t c = hist.counts[std::size_t(b)];
    int bar = peak > 0 && c > 0 ? int(std::round(40.0 * std::log1p(double(c)) / std::log1p(double(peak)))) : 0;
    std::printf("  %12.6g .. %-12.6g %12llu |%s\n", r.lo + b * width, r.lo + (b + 1) * width, (unsigned long long)c,
                std::string(std::size_t(bar), '#').c_str());
  }
}

// A DICOM folder of several series, when none was chosen: the list, instead of an error.
bool listSeries(const InfoOptions& o) {
  std::error_code ec;
  if (!o.input.seriesUid.empty() || !std::filesystem::is_directory(o.input.input, ec)) return false;
  std::vector<DicomSeriesInfo> series;
  try {
    series = listDicomSeries(o.input.input);
  } catch (const VolumeError&) {
    return false;  // not a DICOM folder: loaded as any other input
  }
  if (series.size() < 2) return false;
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const DicomSeriesInfo& s : series)
      list.push_back({{"series_uid", s.uid}, {"modality", s.modality}, {"description", s.description},
                      {"slices", s.slices}, {"files", s.files}});
    std::cout << nlohmann::json{{"file", o.input.input}, {"series", list}}.dump(2) << "\n";
    return true;
  }
  std::printf("%s holds %zu series; choose one with --series UID:\n", o.input.input.c_str(), series.size());
  for (const DicomSeriesInfo& s : series)
    std::printf("  %s  %-6s %5lld slices  %s\n", s.uid.c_str(), s.modality.c_str(), (long long)s.slices,
                s.description.c_str());
  return true;
}

void run(const InfoOptions& o) {
  if (o.bins < 1 || o.bins > 256) throw UsageError("--bins: expected 1..256");
  if (listSeries(o)) return;
  Volume v = o.input.load(o.quiet || o.json);
  ValueHistogram h = computeHistogram(v, o.bins);
  if (o.json)
    std::cout << toJson(v, h).dump(2) << "\n";
  else
    printText(v, h);
}

}  // namespace

void addInfoCommand(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Describe a volume: grid, type, value range, histogram");
  o->input.addTo(*cmd);
  cmd->add_option("--bins", o->bins, "Histogram bins")->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->add_flag("--json", o->json,
                "One JSON object: dims, spacing (mm), origin (mm), direction (an array of 3 columns: column j is "
                "the world direction of voxel axis j, in LPS), type, range, and for DICOM modality, series_uid, "
                "units; a folder of several DICOM series lists them");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
