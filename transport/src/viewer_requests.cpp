#include "viewer_requests.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tilecast/histogram.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"
#include "tilecast/transfer_function.hpp"

namespace tilecast::transport {

namespace {

using nlohmann::json;

json vec(Vec3 v) { return {v.x, v.y, v.z}; }

// Every double goes out at full precision (nlohmann prints the shortest exact form), so a viewer
// that rebuilds the grid computes the very camera the server does.
json gridJson(const Grid& g) {
  return {{"dims", {g.dims[0], g.dims[1], g.dims[2]}},
          {"spacingMm", vec(g.spacingMm)},
          {"originMm", vec(g.originMm)},
          {"direction", {vec(g.direction.column(0)), vec(g.direction.column(1)), vec(g.direction.column(2))}},
          {"patientSpace", g.hasPatientSpace}};
}

json paramsJson(const RenderSettings& s) {
  const Lighting& l = s.lighting;
  json crop = json::array(), clip = json::array();
  if (s.cropped) crop = {s.crop.lo.x, s.crop.hi.x, s.crop.lo.y, s.crop.hi.y, s.crop.lo.z, s.crop.hi.z};
  for (const ClipPlane& c : s.clipPlanes) clip.push_back({c.normal.x, c.normal.y, c.normal.z, c.offsetMm});
  const DoseRendering& d = s.dose;
  // A dose transfer function of the client's own goes back as the object it was given as.
  const json doseTf = d.transferFunction.colourPoints().empty() ? json(d.colourMap)
                                                                  : json::parse(transferFunctionJson(d.transferFunction));
  return {{"mode", toString(s.mode)}, {"shade", s.shade},
          {"light", {l.ambient, l.diffuse, l.specular, l.shininess}},
          {"quality", s.qualityDb}, {"step", s.stepMm}, {"iso", s.isoValue}, {"preintegrate", s.preIntegrate},
          // NaN (chosen for the quality target) has no JSON spelling: null says the same.
          {"ert", std::isnan(s.ertAlpha) ? json(nullptr) : json(s.ertAlpha)}, {"crop", crop}, {"clip", clip},
          {"doseStyle", toString(d.style)}, {"prescription", d.prescriptionGy}, {"doseOpacity", d.opacityPerMm},
          {"isodose", d.levelsPercent}, {"doseTf", doseTf}, {"surfaceOpacity", d.surfaceOpacity},
          {"structureStyle", toString(d.structureStyle)}};
}

// Every field of the scene the frame draws: its name, kind, value range and units.
json fieldsJson(const Scene& scene) {
  json out = json::array();
  for (const Field& f : scene.fields())
    out.push_back({{"name", f.name},
                   {"kind", toString(f.kind)},
                   {"range", {f.volume->range().lo, f.volume->range().hi}},
                   {"units", f.volume->metadata.units}});
  return out;
}

}  // namespace

json histogramReply(const Volume& volume, const FrameRequest& current, const json& request) {
  int bins = 256;
  if (request.contains("bins")) {
    const json& b = request["bins"];
    if (!b.is_number_integer() || b.get<long long>() < 1 || b.get<long long>() > 4096) {
      const std::string shown = b.dump(-1, ' ', false, json::error_handler_t::replace);
      throw std::invalid_argument("bins: expected an integer in 1..4096, got " +
                                  (shown.size() > 40 ? shown.substr(0, 37) + "..." : shown));
    }
    bins = b.get<int>();
  }
  const ValueHistogram h = computeHistogram(volume, bins);
  return {{"type", "histogram"},
          {"range", {h.range.lo, h.range.hi}},
          {"counts", h.counts},
          {"nonFinite", h.nonFinite},
          {"huOffset", guessHuOffset(volume)},
          {"units", volume.metadata.units},
          {"grid", gridJson(volume.grid())},
          {"tf", json::parse(transferFunctionJson(current.scene.primary().transferFunction))},
          {"params", paramsJson(current.settings)},
          {"fields", fieldsJson(current.scene)}};
}

json frameStatsReply(const RenderHandle& current) {
  // done() before stats(): stats taken after a frame is done are its final ones.
  const bool done = current.done();
  const FrameStats s = current.stats();
  json r = {{"type", "frame_stats"}, {"epoch", current.epoch()}, {"done", done}, {"cancelled", s.cancelled},
            {"progress", current.progress()}};
  if (!done || s.cancelled) return r;
  // +infinity (no probe differed) has no JSON spelling: null.
  const json psnr = std::isfinite(s.predictedPsnrDb) ? json(s.predictedPsnrDb) : json(nullptr);
  r.update({{"renderMs", s.totalMs}, {"level0Ms", s.level0Ms}, {"setupMs", s.setupMs}, {"stepMm", s.stepMm},
            {"ertAlpha", s.ertAlpha}, {"predictedPsnrDb", psnr}, {"rays", s.rays},
            {"samples", s.samples}, {"threads", s.threads}, {"emptyTiles", s.emptyTiles}});
  return r;
}

}  // namespace tilecast::transport
