#include "viewer_requests.hpp"

#include <cmath>
#include <stdexcept>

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
  return {{"mode", toString(s.mode)}, {"shade", s.shade},
          {"light", {l.ambient, l.diffuse, l.specular, l.shininess}},
          {"quality", s.qualityDb}, {"stepMm", s.stepMm}, {"iso", s.isoValue}, {"preintegrate", s.preIntegrate},
          // NaN (chosen for the quality target) has no JSON spelling: null says the same.
          {"ert", std::isnan(s.ertAlpha) ? json(nullptr) : json(s.ertAlpha)}};
}

double finiteNumber(const json& j, const char* field) {
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw std::invalid_argument(std::string("field '") + field + "': expected finite numbers");
  return j.get<double>();
}

}  // namespace

json histogramReply(const Volume& volume, const FrameRequest& current, const json& request) {
  int bins = 256;
  if (request.contains("bins")) {
    const json& b = request["bins"];
    if (!b.is_number_integer() || b.get<long long>() < 1 || b.get<long long>() > 4096)
      throw std::invalid_argument("field 'bins': expected an integer in 1..4096");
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
          {"params", paramsJson(current.settings)}};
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

void applyTileAndLight(const json& req, FrameRequest& next) {
  if (req.contains("tile")) {
    const json& t = req["tile"];
    if (!t.is_number_integer()) throw std::invalid_argument("field 'tile': expected an integer tile size in pixels");
    const int tile = t.get<int>();
    // With `levels` too, the tile holds several cells of the given levels (as `render --levels --tile`).
    if (req.contains("levels")) {
      Refinement r{next.refinement.levels, tile};
      r.validate();
      next.refinement = r;
    } else {
      next.refinement = Refinement::fromTileSize(tile);
    }
  }
  if (req.contains("light")) {
    const json& l = req["light"];
    if (!l.is_array() || l.size() != 4)
      throw std::invalid_argument("field 'light': expected [ambient, diffuse, specular, shininess]");
    Lighting light{finiteNumber(l[0], "light"), finiteNumber(l[1], "light"), finiteNumber(l[2], "light"),
                   finiteNumber(l[3], "light")};
    if (light.ambient < 0 || light.diffuse < 0 || light.specular < 0 || light.shininess < 0)
      throw std::invalid_argument("field 'light': every coefficient must be >= 0");
    next.settings.lighting = light;
  }
}

}  // namespace tilecast::transport
