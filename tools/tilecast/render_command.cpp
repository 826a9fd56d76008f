// `tilecast render`: one image of a volume.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <vector>

#include "annotate.hpp"
#include "cli_common.hpp"
#include "model/orbit_view.hpp"
#include "model/session.hpp"

namespace tilecast::cli {

namespace {

struct RenderOptions {
  InputOptions input;
  std::string tf = "auto";
  std::string huOffset = "auto";
  std::string mode = "composite";
  double iso = NAN;
  std::string size = "512x512";
  double azimuth = 0, elevation = 0, zoom = 1.3;
  std::string eye, lookAt, up;
  bool ortho = false;
  double fovDeg = 30;
  double stepMm = 0;
  std::string shade = "on";
  std::string skip = "on";
  int macrocell = 8;
  std::string preintegrate = "off";
  double ert = NAN;  // chosen for the quality
  double qualityDb = 45;
  int threads = 0;
  int levels = 0;  // 0: not given
  int tile = 0;    // 0: not given
  std::string scheduler = "flowgraph";
  std::string layout = "linear";
  int blockSize = 8;
  std::string trace;
  bool reference = false;
  std::string background = "0,0,0";
  std::string window;
  double mu = 0.02;
  double muZero = NAN;
  std::string output;
  bool stats = false;
  bool quiet = false;
  int repeat = 0;  // 0: one frame; N: a warm-up frame, then N timed ones
  std::string session;  // a viewer's saved view
  bool sizeGiven = false;
  bool annotate = false;
};

Refinement chooseRefinement(const RenderOptions& o) {
  try {
    if (o.levels && o.tile) {
      Refinement r{o.levels, o.tile};
      r.validate();
      return r;
    }
    if (o.tile) return Refinement::fromTileSize(o.tile);
    return Refinement::fromLevels(o.levels ? o.levels : 1);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--levels/--tile: ") + e.what());
  }
}

Camera chooseCamera(const RenderOptions& o, const Volume& volume) {
  Projection projection = o.ortho ? Projection::Orthographic : Projection::Perspective;
  bool lookAtGiven = !o.eye.empty() || !o.lookAt.empty() || !o.up.empty();
  if (!lookAtGiven) {
    try {
      return Camera::orbit(volume.grid(), o.azimuth, o.elevation, o.zoom, projection, o.fovDeg);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  if (o.eye.empty() || o.lookAt.empty())
    throw UsageError("--eye and --look-at go together (--up defaults to the volume's up direction)");
  Vec3 up = o.up.empty() ? volume.grid().upDirection() : parseVec3(o.up, "--up");
  try {
    Camera c = Camera::lookAtCamera(parseVec3(o.eye, "--eye"), parseVec3(o.lookAt, "--look-at"), up, projection,
                                    o.fovDeg);
    return c;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

// A viewer's session replaces the camera, the transfer function and the settings it holds (the
// size too, unless --size was given), computed as the viewer and server compute them.
void applySession(const RenderOptions& o, const Volume& volume, RenderSettings& s, ImageSize& size,
                  TransferFunction& tf, Camera& camera, viewer::DoseDisplay& dose) {
  viewer::Session session;
  try {
    session = viewer::loadSession(o.session, volume.range());
    camera = viewer::cameraFor(volume.grid(), session.camera);
    if (session.tf) tf = session.tf->build();
  } catch (const std::exception& e) {
    throw UsageError(std::string("--session: ") + e.what());
  }
  s.mode = session.settings.mode;
  s.shade = session.settings.shade;
  s.lighting = session.settings.lighting;
  s.qualityDb = session.settings.qualityDb;
  s.stepMm = session.settings.stepMm;
  s.preIntegrate = session.settings.preIntegrate;
  if (s.mode == BlendMode::Iso) s.isoValue = session.settings.isoValue;
  if (!o.sizeGiven && session.width > 0 && session.height > 0) size = {session.width, session.height};
  dose = session.dose;
}

// The frames to time: one warm-up frame (it builds the caches a long-running server keeps) and
// `repeat` timed ones, or the one frame.
struct Rendered {
  Image image;
  std::vector<FrameStats> timed;
};

Rendered renderFrames(const RenderOptions& o, const Scene& scene, const FrameRequest& request) {
  Rendered out;
  try {
    Engine engine(scene, EngineOptions{o.threads});
    const int frames = o.repeat > 0 ? o.repeat + 1 : 1;
    for (int i = 0; i < frames; ++i) {
      auto assembler = std::make_shared<ImageAssembler>(request.size, request.refinement, request.settings.background);
      RenderHandle frame = engine.render(request, assembler);
      frame.wait();
      if (o.repeat == 0 || i > 0) out.timed.push_back(frame.stats());
      if (i + 1 == frames) out.image = assembler->image();
    }
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::ordered_json statsJson(const RenderOptions& o, const FrameRequest& request, const TransferFunction& tf,
                         const std::vector<FrameStats>& timed) {
  const FrameStats& stats = timed.back();
  std::vector<double> ms;
  for (const FrameStats& f : timed) ms.push_back(f.totalMs);
  const double renderMs = median(ms);
  nlohmann::ordered_json j = {{"render_ms", renderMs},
                      {"level0_ms", stats.level0Ms},
                      {"setup_ms", stats.setupMs},
                      {"step_mm", stats.stepMm},
                      {"ert", stats.ertAlpha},
                      {"predicted_psnr_db", std::isinf(stats.predictedPsnrDb) ? nlohmann::ordered_json() : nlohmann::ordered_json(stats.predictedPsnrDb)},
                      {"rays", stats.rays},
                      {"samples", stats.samples},
                      {"samples_per_s", renderMs > 0 ? double(stats.samples) / (renderMs / 1000) : 0.0},
                      {"threads", stats.threads},
                      {"width", request.size.width},
                      {"height", request.size.height},
                      {"levels", request.refinement.levels},
                      {"tile", request.refinement.tileSize},
                      {"tile_levels", stats.tileLevels},
                      {"empty_tiles", stats.emptyTiles},
                      {"scheduler", toString(request.scheduler)},
                      {"layout", o.layout},
                      {"input", o.input.input},
                      {"mode", o.mode},
                      {"tf", tf.name}};
  j["render_ms_runs"] = ms;
  return j;
}

void run(const RenderOptions& o) {
  auto ext = std::filesystem::path(o.output).extension().string();
  if (ext != ".png" && ext != ".exr" && ext != ".tif" && ext != ".tiff")
    throw UsageError("-o: expected a .png, .exr or .tif file name, got '" + o.output + "'");
  if (o.repeat < 0) throw UsageError("--repeat: expected a count >= 0");
  if (o.repeat > 0 && o.reference) throw UsageError("--repeat: the reference renders once (drop --repeat or --reference)");
  RenderSettings s;
  s.mode = parseBlendMode(o.mode);  // CLI11 has checked the name
  s.stepMm = o.stepMm;
  s.shade = o.shade == "on";
  s.skipEmptySpace = o.skip == "on";
  s.macrocellSize = o.macrocell;
  s.preIntegrate = o.preintegrate == "on";
  s.ertAlpha = o.ert;
  s.qualityDb = o.qualityDb;
  s.background = parseVec3(o.background, "--background");
  if (!o.window.empty()) s.window = parseRange(o.window, "--window");
  s.muPerMm = o.mu;
  s.muZeroValue = o.muZero;
  s.threads = o.threads;
  ImageSize size = parseSize(o.size, "--size");

  auto volume = std::make_shared<const Volume>(o.input.load(o.quiet));
  if (s.mode == BlendMode::Iso) s.isoValue = std::isnan(o.iso) ? defaultIsoValue(*volume) : o.iso;
  TransferFunction tf = chooseTransferFunction(o.tf, o.huOffset, *volume);
  Camera camera = chooseCamera(o, *volume);
  viewer::DoseDisplay dose;
  if (!o.session.empty()) applySession(o, *volume, s, size, tf, camera, dose);
  const Scene scene = Scene::single(volume, tf);
  FrameRequest request;
  request.scene = scene;
  request.camera = camera;
  request.settings = s;
  request.size = size;
  request.refinement = chooseRefinement(o);
  request.scheduler = parseScheduler(o.scheduler);  // CLI11 has checked the name
  request.layout = o.layout == "blocked" ? VoxelLayout::Blocked : VoxelLayout::Linear;
  request.blockSize = o.blockSize;
  request.recordTrace = !o.trace.empty();
  if (o.reference) {
    // Double precision, a step ≤ 1/16 voxel, no early termination: slow, for error measurements.
    auto start = std::chrono::steady_clock::now();
    Image ref;
    try {
      ref = renderReference(scene, request.camera, s, size);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    writeImage(ref, o.output, true);
    if (o.stats)
      printJson({{"render_ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()},
                 {"reference", true},
                 {"width", size.width},
                 {"height", size.height}});
    return;
  }
  Rendered rendered = renderFrames(o, scene, request);
  if (o.annotate) annotateImage(rendered.image, request.camera, volume->grid(), dose);
  writeImage(rendered.image, o.output);
  if (!o.trace.empty()) writeChromeTrace(rendered.timed.back(), o.trace, o.input.input);
  if (o.stats) printJson(statsJson(o, request, tf, rendered.timed));
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render one image of a volume");
  o->input.addTo(*cmd);
  cmd->add_option("-o,--output", o->output, "Output image: .png, .exr (float) or .tif")->required();
  std::string presets;
  for (const auto& n : presetNames()) presets += (presets.empty() ? "" : ", ") + n;
  cmd->add_option("--tf", o->tf, "Transfer function: a preset (" + presets + "), a .json file, or auto")
      ->capture_default_str();
  cmd->add_option("--hu-offset", o->huOffset, "Stored value of 0 HU for the CT presets, or auto")->capture_default_str();
  cmd->add_option("--mode", o->mode, "composite, mip, minip, average, xray or iso")
      ->check(CLI::IsMember({"composite", "mip", "minip", "average", "xray", "iso"}))
      ->capture_default_str();
  cmd->add_option("--iso", o->iso, "Isosurface value (default: middle of the data range)");
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str()->each([o](const std::string&) {
    o->sizeGiven = true;
  });
  auto* orbit = cmd->add_option_group("Orbit camera", "About the volume centre");
  orbit->add_option("--azimuth", o->azimuth, "Degrees about the volume's up axis")->capture_default_str();
  orbit->add_option("--elevation", o->elevation, "Degrees above the default view")->capture_default_str();
  orbit->add_option("--zoom", o->zoom, "1 fits the volume's bounding sphere; 2 is twice as large")->capture_default_str();
  auto* look = cmd->add_option_group("Look-at camera", "World coordinates in mm");
  look->add_option("--eye", o->eye, "Eye position X,Y,Z");
  look->add_option("--look-at", o->lookAt, "Point looked at X,Y,Z");
  look->add_option("--up", o->up, "Up vector X,Y,Z");
  cmd->add_flag("--ortho", o->ortho, "Orthographic projection");
  cmd->add_option("--fov", o->fovDeg, "Vertical field of view in degrees (perspective)")->capture_default_str();
  cmd->add_option("--quality", o->qualityDb,
                  "Target PSNR in dB against the reference; the step and early termination are chosen for it "
                  "(20..80; 0: fixed defaults, half the smallest spacing and 0.99)")
      ->capture_default_str();
  cmd->add_option("--step", o->stepMm, "Sample step in mm (default: chosen for --quality)");
  cmd->add_option("--shade", o->shade, "Blinn-Phong shading: on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--skip", o->skip, "Empty-space skipping (exact: the image does not change): on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--macrocell", o->macrocell, "Empty-space skipping: cell edge in voxels (2..64)")->capture_default_str();
  cmd->add_option("--preintegrate", o->preintegrate,
                  "Composite: pre-integrated transfer function, classifying each segment by both ends: on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--ert", o->ert, "Early ray termination at this opacity (1 disables; default: chosen for --quality)");
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  auto* prog = cmd->add_option_group("Progressive refinement", "Tiles of T = 2^(L-1) pixels refined over L levels");
  prog->add_option("--levels", o->levels, "Refinement levels L (1: one-shot; default 1)");
  prog->add_option("--tile", o->tile, "Tile size T in pixels, a power of two (implies L = log2 T + 1)");
  prog->add_option("--scheduler", o->scheduler, "flowgraph, queues or levels")
      ->check(CLI::IsMember({"flowgraph", "queues", "levels"}))
      ->capture_default_str();
  prog->add_option("--layout", o->layout, "Voxel layout: linear or blocked")
      ->check(CLI::IsMember({"linear", "blocked"}))
      ->capture_default_str();
  prog->add_option("--block-size", o->blockSize, "Blocked layout: block edge in voxels (2..32)")->capture_default_str();
  prog->add_option("--trace", o->trace, "Write every tile-level task to FILE.json (Chrome trace format)");
  cmd->add_flag("--reference", o->reference,
                "Reference render: double precision, step <= 1/16 voxel, exact TF, no early termination (use .exr)");
  cmd->add_option("--background", o->background, "Background colour R,G,B in 0..1")->capture_default_str();
  cmd->add_option("--window", o->window, "MIP/MinIP/average: data window LO,HI (default: data range)");
  cmd->add_option("--mu", o->mu, "X-ray: attenuation in 1/mm of the densest voxel")->capture_default_str();
  cmd->add_option("--mu-zero", o->muZero, "X-ray: data value of zero attenuation (default: data minimum)");
  cmd->add_option("--session", o->session,
                  "A viewer's saved session (JSON): its camera, transfer function and settings, and its size unless "
                  "--size is given");
  cmd->add_flag("--annotate", o->annotate, "Draw the viewer's orientation marker and dose colour bar into the image");
  cmd->add_flag("--stats", o->stats, "Print one JSON line of render statistics");
  cmd->add_option("--repeat", o->repeat,
                  "Render a warm-up frame, then N timed frames of the same view (--stats: render_ms is their median, "
                  "render_ms_runs each)");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
