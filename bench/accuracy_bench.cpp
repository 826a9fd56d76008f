// Time versus error of the fast renderer, measured against the double-precision reference: sample
// step, early-ray-termination threshold, empty-space skipping, pre-integration, float versus double.
//
// Usage (the data folder defaults to the one beside the repo; TILECAST_DATA overrides it):
//   tilecast_bench_accuracy [--size WxH] [--reps N] [--csv FILE] [--scenes a,b] [--threads N]
//                           [--ref-cache DIR]
//   /usr/bin/python3 bench/plot_accuracy.py accuracy.csv accuracy.png
//
// Per scene the reference (renderReference with its default options: a step of at most 1/16 of the
// smallest spacing, no early termination, no skipping, the exact transfer function) is rendered
// once, or read back from --ref-cache under a key made of everything that shapes it. Each sweep
// point is rendered once as a warm-up, whose image is the one compared (renders are deterministic),
// then timed --reps times; times are wall-clock around the call, so float and double are measured
// alike. The sweep is not a full factorial (280 points, ten times as long, mostly repeating itself):
// the step with and without pre-integration and in double, the threshold at the default step, and
// skipping off at two steps, 23 points per scene. Run on a quiet machine: the header prints
// /proc/loadavg before and after so a busy run can be recognised.

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "bench_machine.hpp"
#include "tilecast/tilecast.hpp"

namespace {

using tilecast::bench::median;
using tilecast::bench::utcNow;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kProgram = "tilecast_bench_accuracy";

// The sweep, in units of the smallest voxel spacing. 0.5 voxels is what RenderSettings::stepMm = 0
// means; that point is rendered with stepMm = 0 so the default really is the default.
constexpr double kDefaultStepVoxels = 0.5;
constexpr double kDefaultErt = 0.99;
constexpr double kStepsVoxels[] = {0.25, 0.5, 1, 2, 4};
constexpr double kErts[] = {0.9, 0.95, 0.98, 0.99, 0.995, 0.999, 1};
constexpr double kSkipOffStepsVoxels[] = {0.5, 1};

// The acceptance criteria the summary checks.
constexpr double kPsnrGoalDb = 45;
constexpr double kSkipTolerance = 1.0 / 255.0;

// Every scene is seen from the CLI's default view.
constexpr double kAzimuthDeg = 0, kElevationDeg = 0, kZoom = 1.3, kFovDeg = 30;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// PSNR of identical images is +inf; CSV and table say "inf".
std::string formatDb(double db) {
  if (std::isinf(db)) return "inf";
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", db);
  return text;
}

// ---------------------------------------------------------------------------------------------
// Scenes

struct SceneSpec {
  const char* key;
  const char* source;  // relative to the data folder, or a phantom spec
  const char* preset;  // "auto": what the CLI picks for the volume
  const char* about;
};

constexpr SceneSpec kScenes[] = {
    {"ct-head-bone", "ct-head/CThead_256x256x113_int16_BE.raw.nhdr", "ct-bone", "CT head, mostly opaque"},
    {"ct-head-glass", "ct-head/CThead_256x256x113_int16_BE.raw.nhdr", "ct-glass",
     "CT head, very transparent: every ray crosses the volume"},
    {"hn-ct", "hn-ct-dose/ct_128x128x128_int16.raw.nhdr", "auto", "head-and-neck CT"},
    {"shepp-logan", "phantom:shepp-logan:256", "auto", "Shepp-Logan phantom"},
};

struct Scene {
  const SceneSpec* spec = nullptr;
  std::shared_ptr<const tilecast::Volume> volume;
  tilecast::TransferFunction tf;
  double huOffset = 0;
  tilecast::Camera camera;
  double spacingMm = 1;  // the smallest; steps are multiples of it
};

bool isPhantom(const SceneSpec& s) { return std::string_view(s.source).starts_with("phantom:"); }

// The CLI's "auto": the name defaultTransferFunction picks, built as a preset with the guessed offset.
tilecast::TransferFunction chooseTransferFunction(const std::string& preset, const tilecast::Volume& volume,
                                                  double huOffset) {
  const std::string name = preset == "auto" ? tilecast::defaultTransferFunction(volume).name : preset;
  return tilecast::presetTransferFunction(name, volume.range(), huOffset);
}

// The selected scenes whose data is present; an absent file is reported and skipped, a file that
// exists but does not load is an error. Scenes on the same file share one volume.
std::vector<Scene> loadScenes(const std::vector<std::string>& keys) {
  std::map<std::string, std::shared_ptr<const tilecast::Volume>> loaded;
  std::vector<Scene> scenes;
  for (const SceneSpec& spec : kScenes) {
    if (std::find(keys.begin(), keys.end(), spec.key) == keys.end()) continue;
    std::string source = spec.source;
    if (!isPhantom(spec)) {
      const fs::path file = tilecast::bench::dataFolder() / spec.source;
      if (!fs::exists(file)) {
        std::printf("# scene %s skipped: %s not found (set TILECAST_DATA to the data folder)\n", spec.key,
                    file.string().c_str());
        continue;
      }
      source = file.string();
    }
    auto& volume = loaded[source];
    if (!volume) volume = std::make_shared<const tilecast::Volume>(tilecast::openVolume(source));
    Scene s;
    s.spec = &spec;
    s.volume = volume;
    s.huOffset = tilecast::guessHuOffset(*volume);
    s.tf = chooseTransferFunction(spec.preset, *volume, s.huOffset);
    s.camera = tilecast::Camera::orbit(volume->grid(), kAzimuthDeg, kElevationDeg, kZoom,
                                       tilecast::Projection::Perspective, kFovDeg);
    s.spacingMm = tilecast::minComponent(volume->grid().spacingMm);
    scenes.push_back(std::move(s));
  }
  return scenes;
}

void printScene(const Scene& s) {
  const auto& g = s.volume->grid();
  const auto range = s.volume->range();
  std::printf("# scene %s: %s; %s, %lldx%lldx%lld %s, spacing %g x %g x %g mm, values %g..%g\n", s.spec->key,
              s.spec->about, s.volume->name.c_str(), (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], std::string(tilecast::toString(s.volume->type())).c_str(), g.spacingMm.x,
              g.spacingMm.y, g.spacingMm.z, range.lo, range.hi);
  std::printf("#   transfer function %s (asked: %s, HU offset %g); 1 voxel = %g mm\n", s.tf.name.c_str(),
              s.spec->preset, s.huOffset, s.spacingMm);
}

// ---------------------------------------------------------------------------------------------
// Sweep points

enum class Precision { Float, Double };

const char* toString(Precision p) { return p == Precision::Float ? "float" : "double"; }

struct Point {
  double stepVoxels = kDefaultStepVoxels;
  double ert = kDefaultErt;
  bool skip = true;
  bool preIntegrate = false;
  Precision precision = Precision::Float;

  bool operator==(const Point&) const = default;
  bool isDefault() const { return *this == Point{}; }
};

// Duplicates (the default point is in every family) are measured once.
std::vector<Point> sweepPoints() {
  std::vector<Point> points;
  auto add = [&](Point p) {
    if (std::find(points.begin(), points.end(), p) == points.end()) points.push_back(p);
  };
  for (double step : kStepsVoxels) add({step, kDefaultErt, true, false, Precision::Float});
  for (double step : kStepsVoxels) add({step, kDefaultErt, true, true, Precision::Float});
  // The double path has no skipping and no pre-integration: only its step and threshold vary.
  for (double step : kStepsVoxels) add({step, kDefaultErt, false, false, Precision::Double});
  for (double ert : kErts) add({kDefaultStepVoxels, ert, true, false, Precision::Float});
  for (double step : kSkipOffStepsVoxels) add({step, kDefaultErt, false, false, Precision::Float});
  return points;
}

// The sweep assumes RenderSettings' defaults; say so loudly if they have moved.
void checkDefaults() {
  const tilecast::RenderSettings d;
  if (d.stepMm != 0 || d.ertAlpha != kDefaultErt || !d.skipEmptySpace || d.preIntegrate)
    std::printf("# WARNING: RenderSettings defaults (stepMm %g, ertAlpha %g, skip %d, preIntegrate %d) differ from "
                "the point marked is_default (0.5 voxel, %g, skip on, pre-integration off)\n",
                d.stepMm, d.ertAlpha, int(d.skipEmptySpace), int(d.preIntegrate), kDefaultErt);
}

struct Measurement {
  Point point;
  double stepMm = 0;
  double medianMs = 0, minMs = 0;
  std::optional<std::uint64_t> samples;  // the double path does not count them
  std::optional<double> setupMs;          // median; the float path's per-frame set-up
  tilecast::ImageDifference error;
  tilecast::Image image;
};

struct Options {
  tilecast::ImageSize size{256, 256};
  int reps = 5;
  std::string csv;
  std::vector<std::string> scenes;
  int threads = 0;
  std::string refCache;
};

tilecast::RenderSettings baseSettings(const Options& o) {
  tilecast::RenderSettings s;
  s.threads = o.threads;
  return s;
}

// What the float path reports of one frame.
struct FloatStats {
  std::optional<std::uint64_t> samples;
  std::optional<double> setupMs;
};

// One frame of the point: the image, and what the float path reports.
tilecast::Image renderPoint(const Scene& scene, const Point& p, const tilecast::RenderSettings& base,
                            tilecast::ImageSize size, FloatStats* floatStats) {
  const double stepMm = p.stepVoxels * scene.spacingMm;
  if (p.precision == Precision::Double)
    return tilecast::renderReference(tilecast::Scene::single(scene.volume, scene.tf), scene.camera, base, size,
                                     tilecast::ReferenceOptions{stepMm, p.ert});
  tilecast::RenderSettings s = base;
  s.stepMm = p.stepVoxels == kDefaultStepVoxels ? 0 : stepMm;
  s.ertAlpha = p.ert;
  s.skipEmptySpace = p.skip;
  s.preIntegrate = p.preIntegrate;
  tilecast::RenderStats stats;
  tilecast::Image image = tilecast::render(tilecast::Scene::single(scene.volume, scene.tf), scene.camera, s, size, &stats);
  floatStats->samples = stats.samples;
  floatStats->setupMs = stats.setupMs;
  return image;
}

Measurement measure(const Scene& scene, const Point& p, const Options& o, const tilecast::Image& reference) {
  const tilecast::RenderSettings base = baseSettings(o);
  Measurement m;
  m.point = p;
  m.stepMm = p.stepVoxels * scene.spacingMm;
  FloatStats fs;
  m.image = renderPoint(scene, p, base, o.size, &fs);  // warm-up: caches, page faults, the pool
  std::vector<double> times, setups;
  for (int rep = 0; rep < o.reps; ++rep) {
    const auto start = Clock::now();
    renderPoint(scene, p, base, o.size, &fs);
    times.push_back(msSince(start));
    if (fs.setupMs) setups.push_back(*fs.setupMs);
  }
  m.samples = fs.samples;
  if (!setups.empty()) m.setupMs = median(setups);
  m.medianMs = median(times);
  m.minMs = *std::min_element(times.begin(), times.end());
  m.error = tilecast::compareImages(m.image, reference);
  return m;
}

// ---------------------------------------------------------------------------------------------
// The reference and its cache

std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t hash = 14695981039346656037ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) hash = (hash ^ p[i]) * 1099511628211ull;
  return hash;
}

void put(std::ostream& out, tilecast::Vec3 v) { out << v.x << ' ' << v.y << ' ' << v.z; }

// Everything the reference image depends on, as text: the cache's key (hashed into the file name,
// compared in full on reuse). The voxels enter by a hash of their bytes, so a changed file is a
// different key. The thread count is left out: images do not depend on it. The reference renderer's
// own code is not in it: clear the cache after changing it.
std::string referenceKey(const Scene& s, const tilecast::RenderSettings& settings, tilecast::ImageSize size) {
  std::ostringstream k;
  k.precision(17);
  const auto& v = *s.volume;
  const auto& g = v.grid();
  const auto bytes = v.bytes();
  k << "tilecast renderReference, default ReferenceOptions\n";
  k << "scene " << s.spec->key << "\nsize " << size.width << 'x' << size.height << '\n';
  k << "volume " << tilecast::toString(v.type()) << " dims " << g.dims[0] << ' ' << g.dims[1] << ' ' << g.dims[2]
    << " spacing ";
  put(k, g.spacingMm);
  k << " origin ";
  put(k, g.originMm);
  k << " direction";
  for (const auto& row : g.direction.m)
    for (double e : row) k << ' ' << e;
  k << " patient-space " << g.hasPatientSpace << " range " << v.range().lo << ' ' << v.range().hi
    << " voxels-fnv1a " << std::hex << fnv1a(bytes.data(), bytes.size()) << std::dec << '\n';
  k << "tf " << s.tf.name << " unit-mm " << s.tf.unitLengthMm() << " colour";
  for (const auto& c : s.tf.colourPoints()) {
    k << ' ' << c.value << ':';
    put(k, c.rgb);
  }
  k << " opacity";
  for (const auto& a : s.tf.opacityPoints()) k << ' ' << a.value << ':' << a.alpha;
  k << "\ncamera eye ";
  put(k, s.camera.eye);
  k << " look-at ";
  put(k, s.camera.lookAt);
  k << " up ";
  put(k, s.camera.up);
  k << " projection " << int(s.camera.projection) << " fov " << s.camera.fovYDeg << " ortho-height "
    << s.camera.orthoHeightMm << '\n';
  const auto& l = settings.lighting;
  k << "settings mode " << tilecast::toString(settings.mode) << " step-mm " << settings.stepMm << " shade "
    << settings.shade << " lighting " << l.ambient << ' ' << l.diffuse << ' ' << l.specular << ' ' << l.shininess
    << " background ";
  put(k, settings.background);
  k << " iso " << settings.isoValue << " window " << settings.window.lo << ' ' << settings.window.hi << " mu "
    << settings.muPerMm << ' ' << settings.muZeroValue << '\n';
  return k.str();
}

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The reference from the cache when its key matches, else rendered (and stored when there is a cache).
tilecast::Image reference(const Scene& scene, const Options& o) {
  const tilecast::RenderSettings settings = baseSettings(o);
  const std::string key = referenceKey(scene, settings, o.size);
  fs::path exr, keyFile;
  if (!o.refCache.empty()) {
    char name[160];
    std::snprintf(name, sizeof name, "%s-%dx%d-%016llx", scene.spec->key, o.size.width, o.size.height,
                  (unsigned long long)fnv1a(key.data(), key.size()));
    exr = fs::path(o.refCache) / (std::string(name) + ".exr");
    keyFile = fs::path(o.refCache) / (std::string(name) + ".txt");
    if (fs::exists(exr) && fs::exists(keyFile) && readText(keyFile) == key) {
      try {
        tilecast::Image image = tilecast::readImage(exr);
        if (image.width == o.size.width && image.height == o.size.height) {
          std::printf("# reference: %s (cached)\n", exr.string().c_str());
          return image;
        }
      } catch (const tilecast::ImageError& e) {
        std::printf("# reference cache unreadable (%s): rendering again\n", e.what());
      }
    }
  }
  const auto start = Clock::now();
  tilecast::Image image = tilecast::renderReference(tilecast::Scene::single(scene.volume, scene.tf), scene.camera, settings, o.size);
  std::printf("# reference: double, step %g mm (1/16 voxel), no ERT, no skipping: %.1f ms\n",
              scene.spacingMm / 16, msSince(start));
  if (!exr.empty()) {
    fs::create_directories(exr.parent_path());
    tilecast::writeImage(image, exr, true);  // float EXR: the cached image is the rendered one, exactly
    std::ofstream(keyFile, std::ios::binary) << key;
    std::printf("# reference stored: %s\n", exr.string().c_str());
  }
  return image;
}

// ---------------------------------------------------------------------------------------------
// Output

class CsvWriter {
 public:
  explicit CsvWriter(const std::string& path) {
    if (path.empty()) return;
    m_out.open(path);
    if (!m_out) throw std::runtime_error("cannot write " + path);
    m_out << "scene,preset,width,height,step_voxels,step_mm,ert,skip,preintegrate,precision,median_ms,min_ms,"
             "psnr_db,rmse,max_abs_error,samples,setup_ms,is_default\n";
  }
  // Rows are flushed as they come, so an interrupted run keeps what it measured.
  void row(const Scene& s, const Options& o, const Measurement& m) {
    if (!m_out.is_open()) return;
    const Point& p = m.point;
    char line[512];
    std::snprintf(line, sizeof line, "%s,%s,%d,%d,%g,%.6g,%g,%d,%d,%s,%.4f,%.4f,%s,%.6e,%.6e,", s.spec->key,
                  s.tf.name.c_str(), o.size.width, o.size.height, p.stepVoxels, m.stepMm, p.ert, int(p.skip),
                  int(p.preIntegrate), toString(p.precision), m.medianMs, m.minMs, formatDb(m.error.psnrDb).c_str(),
                  m.error.rmse, m.error.maxAbsError);
    m_out << line;
    if (m.samples) m_out << *m.samples;
    m_out << ',';
    if (m.setupMs) m_out << *m.setupMs;
    m_out << ',' << int(p.isDefault()) << '\n' << std::flush;
  }

 private:
  std::ofstream m_out;
};

void printTableHeader() {
  std::printf("%-14s %8s %8s %6s %4s %6s %-6s %10s %10s %8s %10s %10s %12s %s\n", "scene", "step_vox", "step_mm",
              "ert", "skip", "preint", "prec", "median_ms", "min_ms", "psnr_db", "rmse", "max_err", "samples",
              "default");
}

void printRow(const Scene& s, const Measurement& m) {
  const Point& p = m.point;
  std::string samples = m.samples ? std::to_string(*m.samples) : "-";
  std::printf("%-14s %8g %8.4g %6g %4s %6s %-6s %10.2f %10.2f %8s %10.3e %10.3e %12s %s\n", s.spec->key,
              p.stepVoxels, m.stepMm, p.ert, p.skip ? "on" : "off", p.preIntegrate ? "on" : "off",
              toString(p.precision), m.medianMs, m.minMs, formatDb(m.error.psnrDb).c_str(), m.error.rmse,
              m.error.maxAbsError, samples.c_str(), p.isDefault() ? "*" : "");
  std::fflush(stdout);
}

struct SceneSummary {
  std::string key;
  double defaultPsnrDb = 0;
  double skipSpeedup = 0;   // median time skip off / on at the default step
  double setupMs = 0;       // default point: the per-frame set-up (FrameStats::setupMs)
  double maxSkipDiff = 0;   // over the steps measured both ways
  double referenceMs = 0, sweepMs = 0;  // wall time spent on the scene
};

// Skip off against the matching skip-on point: the speed-up at the default step and the largest
// difference at any step measured both ways (skipping is meant to be exact).
void compareSkip(const std::vector<Measurement>& ms, SceneSummary& summary) {
  for (const auto& off : ms) {
    if (off.point.skip || off.point.precision != Precision::Float) continue;
    Point onPoint = off.point;
    onPoint.skip = true;
    auto on = std::find_if(ms.begin(), ms.end(), [&](const Measurement& m) { return m.point == onPoint; });
    if (on == ms.end()) continue;
    const double diff = tilecast::compareImages(off.image, on->image).maxAbsError;
    summary.maxSkipDiff = std::max(summary.maxSkipDiff, diff);
    std::printf("# skip on vs off at %g voxel: on %.2f ms, off %.2f ms (%.2fx), max |difference| %.3e\n",
                onPoint.stepVoxels, on->medianMs, off.medianMs, off.medianMs / on->medianMs, diff);
    if (onPoint.isDefault()) summary.skipSpeedup = off.medianMs / on->medianMs;
  }
}

SceneSummary runScene(const Scene& scene, const Options& o, CsvWriter& csv) {
  SceneSummary summary;
  summary.key = scene.spec->key;
  std::printf("\n## %s (%s)\n", scene.spec->key, scene.tf.name.c_str());
  auto start = Clock::now();
  const tilecast::Image ref = reference(scene, o);
  summary.referenceMs = msSince(start);
  start = Clock::now();
  printTableHeader();
  std::vector<Measurement> ms;
  for (const Point& p : sweepPoints()) {
    ms.push_back(measure(scene, p, o, ref));
    printRow(scene, ms.back());
    csv.row(scene, o, ms.back());
    if (p.isDefault()) {
      summary.defaultPsnrDb = ms.back().error.psnrDb;
      summary.setupMs = ms.back().setupMs.value_or(0);
    }
  }
  summary.sweepMs = msSince(start);
  compareSkip(ms, summary);
  std::printf("# %s: reference %.1f s, sweep %.1f s\n", scene.spec->key, summary.referenceMs / 1000,
              summary.sweepMs / 1000);
  return summary;
}

void printSummary(const std::vector<SceneSummary>& summaries) {
  std::printf("\n## summary: default settings (0.5 voxel, ERT %g, skip on, pre-integration off, float)\n",
              kDefaultErt);
  std::printf("%-14s %12s %8s %13s %13s %8s %9s\n", "scene", "default_psnr", ">=45dB", "skip_speedup",
              "max_skip_diff", "<=1/255", "setup_ms");
  for (const auto& s : summaries)
    std::printf("%-14s %9s dB %8s %12.2fx %13.3e %8s %9.3f\n", s.key.c_str(), formatDb(s.defaultPsnrDb).c_str(),
                s.defaultPsnrDb >= kPsnrGoalDb ? "PASS" : "FAIL", s.skipSpeedup, s.maxSkipDiff,
                s.maxSkipDiff <= kSkipTolerance ? "PASS" : "FAIL", s.setupMs);
  std::printf("# setup_ms: a frame's transfer-function table, macrocell classification and empty-tile search\n"
              "# (median), i.e. what a transfer-function change costs\n");
  double total = 0;
  for (const auto& s : summaries) total += s.referenceMs + s.sweepMs;
  std::printf("# wall time: %.1f s\n", total / 1000);
}

// ---------------------------------------------------------------------------------------------
// Arguments

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int parseInt(std::string_view text, const char* option, int lo) {
  int value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < lo)
    throw UsageError(std::string(option) + ": expected an integer >= " + std::to_string(lo) + ", got '" +
                     std::string(text) + "'");
  return value;
}

std::vector<std::string> allSceneKeys() {
  std::vector<std::string> keys;
  for (const auto& s : kScenes) keys.emplace_back(s.key);
  return keys;
}

std::vector<std::string> parseScenes(const std::string& text) {
  const auto known = allSceneKeys();
  std::vector<std::string> keys;
  std::istringstream in(text);
  for (std::string key; std::getline(in, key, ',');) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw UsageError("--scenes: unknown scene '" + key + "' (known: " + list + ")");
    }
    keys.push_back(key);
  }
  if (keys.empty()) throw UsageError("--scenes: expected a comma-separated list");
  return keys;
}

Options parseOptions(int argc, char** argv) {
  Options o;
  o.scenes = allSceneKeys();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") throw UsageError("");
    if (i + 1 >= argc) throw UsageError("unknown or incomplete option " + arg);
    const std::string value = argv[++i];
    if (arg == "--size") {
      const auto x = value.find('x');
      if (x == std::string::npos) throw UsageError("--size: expected WxH, got '" + value + "'");
      o.size = {parseInt(std::string_view(value).substr(0, x), "--size", 1),
                parseInt(std::string_view(value).substr(x + 1), "--size", 1)};
    } else if (arg == "--reps") {
      o.reps = parseInt(value, "--reps", 1);
    } else if (arg == "--csv") {
      o.csv = value;
    } else if (arg == "--scenes") {
      o.scenes = parseScenes(value);
    } else if (arg == "--threads") {
      o.threads = parseInt(value, "--threads", 0);
    } else if (arg == "--ref-cache") {
      o.refCache = value;
    } else {
      throw UsageError("unknown option " + arg);
    }
  }
  return o;
}

int usage(const std::string& message) {
  if (!message.empty()) std::fprintf(stderr, "%s: %s\n", kProgram, message.c_str());
  std::fprintf(stderr,
               "usage: %s [--size WxH] [--reps N] [--csv FILE] [--scenes a,b] [--threads N] [--ref-cache DIR]\n"
               "  --size WxH       image size (default 256x256)\n"
               "  --reps N         timed frames per point, after one warm-up; the median is reported (default 5)\n"
               "  --csv FILE       one row per point\n"
               "  --scenes a,b     any of ct-head-bone, ct-head-glass, hn-ct, shepp-logan (default all)\n"
               "  --threads N      render threads, 0 = all hardware threads (default 0)\n"
               "  --ref-cache DIR  keep reference images in DIR and reuse them when nothing they depend on changed\n",
               kProgram);
  return 2;
}

void printHeader(const Options& o) {
  const unsigned hw = std::thread::hardware_concurrency();
  std::printf("# %s\n", kProgram);
  std::printf("# cpu: %s\n# hardware threads: %u, threads used: %d\n", tilecast::bench::cpuModel().c_str(), hw,
              o.threads > 0 ? o.threads : int(hw));
  std::printf("# build: %s, compiler %s\n# date: %s\n# loadavg at start: %s\n", TILECAST_BUILD_CONFIG, __VERSION__,
              utcNow().c_str(), tilecast::bench::loadAverage().c_str());
  std::printf("# data folder: %s\n", tilecast::bench::dataFolder().string().c_str());
  std::printf("# image %dx%d; camera orbit azimuth %g, elevation %g, zoom %g, perspective fov %g; shading on\n",
              o.size.width, o.size.height, kAzimuthDeg, kElevationDeg, kZoom, kFovDeg);
  std::printf("# time: wall clock per frame, median (and min) of %d after 1 warm-up; error against the reference "
              "over RGB in 0..1\n", o.reps);
  std::printf("# reference cache: %s\n", o.refCache.empty() ? "none" : o.refCache.c_str());
  checkDefaults();
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    options = parseOptions(argc, argv);
  } catch (const UsageError& e) {
    const int code = usage(e.what());
    return *e.what() ? code : 0;  // --help
  }
  try {
    printHeader(options);
    const auto loadStart = Clock::now();
    const std::vector<Scene> scenes = loadScenes(options.scenes);
    for (const auto& s : scenes) printScene(s);
    std::printf("# scenes loaded in %.1f s\n", msSince(loadStart) / 1000);
    CsvWriter csv(options.csv);
    std::vector<SceneSummary> summaries;
    for (const auto& scene : scenes) summaries.push_back(runScene(scene, options, csv));
    printSummary(summaries);
    std::printf("# loadavg at end: %s\n", tilecast::bench::loadAverage().c_str());
    if (!options.csv.empty()) std::printf("# csv: %s\n", options.csv.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", kProgram, e.what());
    return 1;
  }
  return 0;
}
