// Error-controlled sampling (tilecast/quality.hpp): probe rays at candidate steps against the same
// rays at a fine step, coarsest candidate first.
#include "tilecast/quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/check.hpp"
#include "render/tile_render.hpp"
#include "setup/empty_tiles.hpp"
#include "setup/frame_setup.hpp"
#include "volume/volume_cache.hpp"

namespace tilecast {

namespace {

// Enough probes that the mean squared error over them is within about ±15 % (±0.6 dB) of the
// mean over a view's pixels, for the scenes of docs/BENCHMARKS.md; the margin covers that.
constexpr int kProbes = 768;
constexpr double kMarginDb = 1.0;
// A view is checked on about this many of its own pixels (a regular lattice), with a margin for
// the sampling noise of the estimate over so many pixels.
constexpr int kViewProbes = 1024;
// ... among the pixels of the tiles of this size onto which the visible voxels project.
constexpr int kViewTile = 16;
constexpr double kViewMarginDb = 1.0;
// A step between two rungs aims this far inside the view's margin, so that its own check seldom
// fails, and is tried only where it is at least kLeastGain coarser than the rung below it.
constexpr double kAimDb = 0.25, kLeastGain = 1.02;
// How far below the target the look's estimate of a coarser step (carried over to the view) may
// be, for the view to take that step: about the look's own noise (its 768 probes), far less than
// the drop where a coarse step starts to miss thin structures.
constexpr double kLookSlackDb = 1.0;
// Candidate steps, in units of the smallest voxel spacing: 8 down to 1/16 by factors of 2^(1/4).
// Smooth, transparent looks beat a 45 dB target by 7–17 dB at 4 voxels (unshaded glass), so the
// ladder goes on to 8: whatever the step, the probes judge it against a reference at a quarter
// voxel at most, so a coarse step is taken only where the error stays within the target.
constexpr double kCoarsestStep = 8.0, kFinestStep = 1.0 / 16, kLadder = 1.189207115002721;  // 2^(1/4)
// ... and at most a quarter of the volume's shortest side, so that a ray across it always has
// several samples: what the probes compare is colour, and a value the colours do not show (an
// average beside NaN voxels, a window that maps everything alike) must not rest on one sample.
constexpr double kSamplesAcross = 4;

double coarsestStepMm(const Grid& grid) {
  double shortest = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) shortest = std::min(shortest, double(grid.dims[a]) * grid.spacingMm[a]);
  return std::min(kCoarsestStep * minComponent(grid.spacingMm), shortest / kSamplesAcross);
}
// The probes' reference: a step four times finer than the candidate it judges, at most a quarter
// voxel, and early termination so late that what it leaves (1e-4) is far below any target.
constexpr double kReferenceErt = 0.9999;
constexpr double kRichardson = 16.0 / 15.0;

// A deterministic generator (splitmix64): the probes must be the same on every machine and run.
struct Rng {
  std::uint64_t state;
  double next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * 0x1.0p-53;  // [0, 1)
  }
};

// Rays from uniformly random directions through uniformly random points of the disc of the
// volume's bounding sphere across each direction: orthographic views from every side, as many
// as meet the volume's cell box.
std::vector<Ray> probeRays(const Grid& grid) {
  const Vec3 centre = grid.centreMm();
  const double radius = grid.radiusMm();
  const Mat3 voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  const Bounds3 box = grid.voxelBounds();
  Rng rng{0x7157ca57ull};
  std::vector<Ray> rays;
  for (int attempt = 0; attempt < 8 * kProbes && int(rays.size()) < kProbes; ++attempt) {
    const double z = 2 * rng.next() - 1, phi = 2 * std::numbers::pi * rng.next();
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3 dir{s * std::cos(phi), s * std::sin(phi), z};
    const Vec3 helper = std::fabs(dir.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    const Vec3 e1 = normalize(cross(dir, helper)), e2 = cross(dir, e1);
    const double r = radius * std::sqrt(rng.next()), theta = 2 * std::numbers::pi * rng.next();
    const Vec3 origin = centre + e1 * (r * std::cos(theta)) + e2 * (r * std::sin(theta)) - dir * (2 * radius);
    const Ray voxelRay{voxelFromWorld * (origin - grid.originMm), voxelFromWorld * dir};
    if (!clipRay(voxelRay, box).empty()) rays.push_back({origin, dir});
  }
  return rays;
}

// The probes' colours as a frame with `s` (step and early termination concrete) would give them,
// over the background.
std::vector<detail::Vec3f> traceProbes(const Scene& scene, const RenderSettings& s, const std::vector<Ray>& rays) {
  const Grid& grid = scene.primary().volume->grid();
  const detail::FrameSetup f =
      detail::makeFrameSetup(scene, Camera::orbit(grid, 0, 0), s, {1, 1}, detail::VoxelCellsWhen::IfKept);
  const detail::RayTracer trace = detail::makeRayTracer(f, *scene.primary().volume);
  std::vector<detail::Vec3f> rgb(rays.size());
  const float bgR = float(s.background.x), bgG = float(s.background.y), bgB = float(s.background.z);
  tbb::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
    const detail::PixelResult p = trace(rays[i]);
    const float t = 1.f - p.a;
    rgb[i] = {p.r + t * bgR, p.g + t * bgG, p.b + t * bgB};
  });
  return rgb;
}

// The probes' error against the reference: the root mean square over the probes and the three
// channels, and how far its mean square may be off for the probes being a sample, in dB (the
// standard error of the mean of their squared errors, as 10·log10(1 + error / mean)). Summed in
// probe order, so neither depends on the thread count.
struct ProbeError {
  double rms = 0, noiseDb = 0;
};

ProbeError probeError(const std::vector<detail::Vec3f>& a, const std::vector<detail::Vec3f>& b) {
  TILECAST_CHECK_EQ(a.size(), b.size());
  if (a.empty()) return {};
  double sum = 0, squares = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double dr = a[i].x - b[i].x, dg = a[i].y - b[i].y, db = a[i].z - b[i].z;
    const double e = dr * dr + dg * dg + db * db;
    sum += e;
    squares += e * e;
  }
  const double n = double(a.size()), mean = sum / n;
  const double spread = std::sqrt(std::max(0.0, squares / n - mean * mean) / n);
  return {std::sqrt(sum / (3.0 * n)), mean > 0 ? 10 * std::log10(1 + spread / mean) : 0};
}

double psnrOf(double rms) { return rms > 0 ? -20 * std::log10(rms) : std::numeric_limits<double>::infinity(); }

// Early termination that leaves at most a quarter of the target's error (−12 dB) behind whatever
// lies beyond: the safe choice, and where the search starts.
double ertFor(double qualityDb) { return 1 - std::pow(10.0, -(qualityDb + 12) / 20); }

// Looser early termination, tried once a step meets the target with ertFor's, tightest first and
// on while the probes still meet it: rays end at a transmission of 10^(−(target − x)/20) for these
// x, at most kLoosestTransmission. A ray's last sample takes the rest of its transmission
// (composite.hpp, Accumulator), so ending it errs only by how much what lies beyond differs from
// that sample's colour: inside one material, little. On the bone scenes of docs/BENCHMARKS.md §5
// the probes end rays at 1.8–3 % and take 4–35 % fewer samples.
//
// The cap bounds what any one pixel can lose, which the probes' mean error does not: a faint
// structure behind 97 % opaque bone loses at most 3 % of its colour (8 of 255 levels), where 10 %
// would let a vessel behind thin bone fade without the image's PSNR noticing. VTK's fixed-point
// caster drops what lies behind 99.2 %.
constexpr double kLooserErtDb[] = {0, 5, 10, 15};
constexpr double kLoosestTransmission = 0.03;
std::vector<double> looserErts(double qualityDb) {
  std::vector<double> erts;  // tightest first
  for (double x : kLooserErtDb) {
    const double ert = 1 - std::min(kLoosestTransmission, std::pow(10.0, -(qualityDb - x) / 20));
    if (ert < (erts.empty() ? ertFor(qualityDb) : erts.back())) erts.push_back(ert);
  }
  return erts;
}

// What changes the image and so the choice; the camera does not. Hexadecimal floats: exact.
std::string lookKey(const Scene& scene, const RenderSettings& s) {
  std::string key;
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%a,", v);
    key += buf;
  };
  key += "sampling:" + std::string(toString(s.mode)) + (s.shade ? ",shade," : ",flat,") +
         (s.preIntegrate ? "preint," : "point,");
  for (double v : {s.qualityDb, s.stepMm, s.ertAlpha, s.lighting.ambient, s.lighting.diffuse, s.lighting.specular,
                   s.lighting.shininess, s.isoValue, s.background.x, s.background.y, s.background.z, s.window.lo,
                   s.window.hi, s.muPerMm, s.muZeroValue})
    num(v);
  if (s.dose.insideBody) key += "body,", num(s.dose.bodyValue);
  if (s.cropped)
    for (int a = 0; a < 3; ++a) key += "crop,", num(s.crop.lo[a]), num(s.crop.hi[a]);
  for (const ClipPlane& c : s.clipPlanes) key += "clip,", num(c.normal.x), num(c.normal.y), num(c.normal.z), num(c.offsetMm);
  // Every field's look; the fields after the first also by volume (the key is kept with the
  // primary's volume) and grid placement.
  for (int i = 0; i < scene.size(); ++i) {
    const Field& field = scene.fields()[std::size_t(i)];
    const TransferFunction tf = i == 0 ? field.transferFunction : classifyingFunction(field, s);
    if (i > 0) {
      std::snprintf(buf, sizeof buf, "|field %p,", static_cast<const void*>(field.volume.get()));
      key += buf;
      const Grid& g = field.volume->grid();
      for (double v : {g.originMm.x, g.originMm.y, g.originMm.z, g.spacingMm.x, g.spacingMm.y, g.spacingMm.z,
                       double(g.dims[0]), double(g.dims[1]), double(g.dims[2]), field.volume->range().lo,
                       field.volume->range().hi})
        num(v);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) num(g.direction.m[r][c]);
    }
    num(tf.unitLengthMm());
    for (const ColourPoint& p : tf.colourPoints()) num(p.value), num(p.rgb.x), num(p.rgb.y), num(p.rgb.z);
    key += "|";
    for (const OpacityPoint& p : tf.opacityPoints()) num(p.value), num(p.alpha);
    key += "|surfaces,";
    for (const SurfaceLevel& l : fieldSurfaces(field, s)) num(l.value), num(l.colour.x), num(l.colour.y), num(l.colour.z), num(l.alpha), key += l.outline ? "outline," : "";
  }
  return key;
}

// Probe colours against a reference of the same probes at a quarter of the finest step judged so
// far, without (practically) early termination: the reference is traced once and refined only
// when a candidate comes within four times its step.
class ProbeJudge {
 public:
  // `share`: the part of the image (or of whatever the estimate is over) that the rays stand for;
  // the rest has no error. `noiseAboveDb`: an estimate whose standard error (ProbeError) exceeds
  // this counts as worse by the excess (+∞: never).
  ProbeJudge(const Scene& scene, const RenderSettings& s, std::vector<Ray> rays, double spacingMm, double share = 1,
             double noiseAboveDb = INFINITY)
      : m_scene(scene), m_settings(s), m_rays(std::move(rays)), m_spacing(spacingMm), m_share(share),
        m_noiseAboveDb(noiseAboveDb) {}

  // The root-mean-square error of the probes traced at `stepMm` with early termination `ert`.
  double rms(double stepMm, double ert) {
    const double wanted = std::min(0.25 * m_spacing, 0.25 * stepMm);
    if (m_reference.empty() || m_referenceStep > wanted * 1.001) {
      RenderSettings fine = m_settings;
      fine.stepMm = m_referenceStep = wanted;
      fine.ertAlpha = kReferenceErt;
      m_reference = traceProbes(m_scene, fine, m_rays);
    }
    RenderSettings probe = m_settings;
    probe.stepMm = stepMm;
    probe.ertAlpha = ert;
    // The reference's own error is about (1/4)² of the candidate's, and mostly of the same sign,
    // so the difference understates the candidate's error by that much (Richardson).
    const ProbeError e = probeError(traceProbes(m_scene, probe, m_rays), m_reference);
    // Where the probes' own spread says the estimate may be off by more than the margin covers
    // (a few probes carry the error), it counts as that much worse.
    const double excessDb = std::max(0.0, e.noiseDb - m_noiseAboveDb);
    return e.rms * kRichardson * std::sqrt(m_share) * std::pow(10.0, excessDb / 20);
  }

 private:
  const Scene& m_scene;
  const RenderSettings& m_settings;
  std::vector<Ray> m_rays;
  double m_spacing;
  double m_share;
  double m_noiseAboveDb;
  double m_referenceStep = 0;
  std::vector<detail::Vec3f> m_reference;
};

double allowedRms(double qualityDb, double marginDb) { return std::pow(10.0, -(qualityDb + marginDb) / 20); }

// Whether early termination is ours to choose among looserErts(): composite frames of one field
// that leave it to the engine. With a dose or structures over the anatomy, what lies beyond a
// ray's end may be a surface or a band of another colour, faint in the image's error but not to
// the reader of a plan: those keep ertFor's.
bool ertChosen(const Scene& scene, const RenderSettings& s) {
  return std::isnan(s.ertAlpha) && s.mode == BlendMode::Composite && scene.size() == 1;
}

// The look's choice, and what its probes said of each rung of the ladder down to the one chosen
// (its error with ertFor's early termination), coarsest first.
struct Look {
  SamplingChoice choice;
  std::vector<std::pair<double, double>> rungs;  // (step mm, RMS error)
};

// The camera-independent choice: the coarsest step of the ladder whose probes from every side
// meet the target with the margin (with ertFor's early termination), then the loosest early
// termination that still does at that step.
Look search(const Scene& scene, const RenderSettings& s) {
  Look look;
  SamplingChoice& c = look.choice;
  c.chosen = true;
  c.ertAlpha = std::isnan(s.ertAlpha) ? (s.mode == BlendMode::Composite ? ertFor(s.qualityDb) : 1.0) : s.ertAlpha;
  const double spacing = minComponent(scene.primary().volume->grid().spacingMm);
  if (s.stepMm > 0) {  // only early termination was left to us: no probe needed
    c.stepMm = s.stepMm;
    return look;
  }
  ProbeJudge judge(scene, s, probeRays(scene.primary().volume->grid()), spacing);
  // A chosen step obeys the same bounds as a given one (the smallest step, the sample budget).
  const double floorMm = smallestStepMm(scene.primary().volume->grid());
  const double finest = std::max(kFinestStep * spacing, floorMm);
  for (double h = std::max(coarsestStepMm(scene.primary().volume->grid()), finest); h >= finest * 0.999; h /= kLadder) {
    c.stepMm = std::max(h, floorMm);
    const double rms = judge.rms(c.stepMm, c.ertAlpha);
    c.predictedPsnrDb = psnrOf(rms);
    look.rungs.emplace_back(c.stepMm, rms);
    if (rms > allowedRms(s.qualityDb, kMarginDb)) continue;
    if (ertChosen(scene, s))  // tighter to looser, while the probes still meet the target
      for (double ert : looserErts(s.qualityDb)) {
        const double looser = judge.rms(c.stepMm, ert);
        if (looser > allowedRms(s.qualityDb, kMarginDb)) break;
        c.ertAlpha = ert;
        c.predictedPsnrDb = psnrOf(looser);
      }
    return look;
  }
  c.belowTarget = true;
  return look;
}

// The look's estimate at step h, in dB: a rung's own, or interpolated in log step between the two
// rungs around h (the coarser one's where the finer saw no error at all); −∞ beyond the coarsest
// rung probed (nothing is known there) and +∞ below the finest (the look's step).
double lookPsnrAt(const Look& look, double h) {
  const auto& r = look.rungs;  // coarsest first; the last is the look's step
  if (r.empty() || h > r.front().first * 1.001) return -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (std::abs(h / r[i].first - 1) <= 0.001) return psnrOf(r[i].second);
    if (i + 1 < r.size() && h < r[i].first && h > r[i + 1].first) {
      const double coarse = psnrOf(r[i].second), fine = psnrOf(r[i + 1].second);
      if (!std::isfinite(fine)) return coarse;
      const double w = std::log(r[i].first / h) / std::log(r[i].first / r[i + 1].first);
      return (1 - w) * coarse + w * fine;
    }
  }
  return std::numeric_limits<double>::infinity();
}

// The view's probes and the part of the image they stand for: the pixel centres of a regular
// lattice over the tiles (kViewTile pixels) onto which the voxels the transfer function may show
// project, about kViewProbes of them (all such pixels of a small image). Every other pixel is the
// background in the frame and in the reference alike, so a small object gets the probes, not the
// empty image around it. The lattice does not depend on the frame's tiles or levels, so every
// refinement of a view samples alike.
struct ViewProbes {
  std::vector<Ray> rays;
  double share = 1;
};

ViewProbes viewRays(const Scene& scene, const RenderSettings& s, const Camera& camera, ImageSize size) {
  RenderSettings geometry = s;
  geometry.stepMm = 1;
  geometry.ertAlpha = 1;
  const detail::FrameSetup f =
      detail::makeFrameSetup(scene, camera, geometry, size, detail::VoxelCellsWhen::IfKept);
  const TileGrid tiles(size.width, size.height, kViewTile);
  const std::vector<std::uint8_t> empty = detail::findEmptyTiles(f, tiles);
  double pixels = 0;
  for (int t = 0; t < tiles.count(); ++t)
    if (!empty[std::size_t(t)]) pixels += double(tiles.tile(t).width) * tiles.tile(t).height;
  ViewProbes v;
  v.share = pixels / (double(size.width) * size.height);
  const int stride = std::max(1, int(std::lround(std::sqrt(pixels / kViewProbes))));
  for (int y = stride / 2; y < size.height; y += stride)
    for (int x = stride / 2; x < size.width; x += stride)
      if (!empty[std::size_t(tiles.indexOf(x / kViewTile, y / kViewTile))]) v.rays.push_back(detail::pixelRay(f, x, y));
  if (v.rays.empty()) v.share = 0;
  return v;
}

// The look's choice for resolved settings that leave something to choose, from the volume's cache
// (the choice, then the rungs' steps and errors) or worked out and kept there.
Look lookOf(const Scene& scene, const RenderSettings& s) {
  const Volume& volume = *scene.primary().volume;
  const std::string key = lookKey(scene, s);
  const std::vector<double> kept = VolumeCache::memo(volume, key);
  Look look;
  if (kept.size() >= 4 && kept.size() % 2 == 0) {
    look.choice = {kept[0], kept[1], kept[2], true, kept[3] != 0};
    for (std::size_t i = 4; i + 1 < kept.size(); i += 2) look.rungs.emplace_back(kept[i], kept[i + 1]);
    return look;
  }
  look = search(scene, s);
  const SamplingChoice& c = look.choice;
  std::vector<double> keep = {c.stepMm, c.ertAlpha, c.predictedPsnrDb, c.belowTarget ? 1.0 : 0.0};
  for (const auto& [step, rms] : look.rungs) keep.push_back(step), keep.push_back(rms);
  VolumeCache::remember(volume, key, std::move(keep));
  return look;
}

}  // namespace

SamplingChoice chooseSampling(const Scene& scene, const RenderSettings& settings) {
  const RenderSettings s = resolveSettings(settings, scene, {1, 1});
  SamplingChoice c;
  if (s.stepMm > 0 && !std::isnan(s.ertAlpha)) {  // nothing left to choose (or no quality target)
    c.stepMm = s.stepMm;
    c.ertAlpha = s.ertAlpha;
    return c;
  }
  return lookOf(scene, s).choice;
}

SamplingChoice chooseSampling(const Scene& scene, const RenderSettings& settings, const Camera& camera,
                              ImageSize size) {
  const RenderSettings looks = resolveSettings(settings, scene, {1, 1});
  if (looks.stepMm > 0) return chooseSampling(scene, settings);  // the step is given: nothing to judge
  const Look look = lookOf(scene, looks);
  SamplingChoice c = look.choice;
  const RenderSettings s = resolveSettings(settings, scene, size);
  const double spacing = minComponent(scene.primary().volume->grid().spacingMm);
  ViewProbes probes = viewRays(scene, s, camera, size);
  // The margin covers at least one standard error of the view's estimate.
  ProbeJudge judge(scene, s, std::move(probes.rays), spacing, probes.share, kViewMarginDb);
  const double allowed = allowedRms(s.qualityDb, kViewMarginDb);
  // The view's own pixels: the look's early termination made safe (ertFor) and then finer steps
  // while they miss the target, coarser steps while they meet it (and the look allows them), then
  // one step between the last rung that meets it and the next.
  double rms = judge.rms(c.stepMm, c.ertAlpha);
  const double lookErt = c.ertAlpha, lookStep = c.stepMm;
  // A step coarser than the look's is one its probes from every side found wanting: the view may
  // take it where its own pixels meet the target with the margin, and where the look's estimate
  // there, raised by as much as this view's pixels beat the look's probes at the look's step,
  // comes within kLookSlackDb of the target. The view's lattice can miss the few pixels that
  // hold most of the error (a thin shell that a coarse step passes through); the look's probes,
  // from every side, see such a shell where it is: their estimate falls by several dB in a rung.
  const double easier = psnrOf(rms) - lookPsnrAt(look, lookStep);
  auto lookAllows = [&](double h) {
    return h <= lookStep * 1.001 || lookPsnrAt(look, h) + easier >= s.qualityDb - kLookSlackDb;
  };
  const bool looser = rms > allowed && ertChosen(scene, s) && lookErt < ertFor(s.qualityDb);
  if (looser) {
    c.ertAlpha = ertFor(s.qualityDb);
    rms = judge.rms(c.stepMm, c.ertAlpha);
  }
  const double floorMm = smallestStepMm(scene.primary().volume->grid());
  const double finest = std::max(kFinestStep * spacing, floorMm);
  bool finer = false;
  double missedStep = 0, missedRms = 0;  // the rung above the step kept, where the view missed
  while (rms > allowed && c.stepMm / kLadder >= finest * 0.999) {
    missedStep = c.stepMm, missedRms = rms;
    c.stepMm = std::max(c.stepMm / kLadder, floorMm);
    rms = judge.rms(c.stepMm, c.ertAlpha);
    finer = true;
  }
  // At the finer step that meets the target, the look's early termination may do so again.
  if (looser && finer && rms <= allowed) {
    const double again = judge.rms(c.stepMm, lookErt);
    if (again <= allowed) c.ertAlpha = lookErt, rms = again;
  }
  // Coarser only where the look's step was not already found wanting: after a finer step, the
  // next coarser one is the step that missed.
  const double coarsest = coarsestStepMm(scene.primary().volume->grid());
  while (!finer && rms <= allowed && c.stepMm * kLadder <= coarsest * 1.001 && lookAllows(c.stepMm * kLadder)) {
    const double coarser = judge.rms(c.stepMm * kLadder, c.ertAlpha);
    if (coarser > allowed) {
      missedStep = c.stepMm * kLadder, missedRms = coarser;
      break;
    }
    c.stepMm *= kLadder;
    rms = coarser;
  }
  // Between the rungs (a factor of 1.19 apart): the error grows about as a power of the step, so
  // the step kept and the rung above it that missed place the step where the view meets the
  // target kAimDb inside the margin. It is taken if its own pixels meet the target; one try, as
  // each estimate has its noise and the coarsest of many that pass would be the luckiest.
  if (missedStep > 0 && rms > 0 && rms <= allowed) {
    const double power = std::log(missedRms / rms) / std::log(missedStep / c.stepMm);
    const double aim = allowedRms(s.qualityDb, kViewMarginDb + kAimDb);
    const double between = power > 0 ? c.stepMm * std::pow(aim / rms, 1 / power) : 0;
    if (between > c.stepMm * kLeastGain && between < missedStep && lookAllows(between)) {
      const double at = judge.rms(between, c.ertAlpha);
      if (at <= allowed) c.stepMm = between, rms = at;
    }
  }
  c.predictedPsnrDb = psnrOf(rms);
  c.belowTarget = rms > allowed;
  return c;
}

}  // namespace tilecast
