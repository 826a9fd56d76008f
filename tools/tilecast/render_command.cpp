// `tilecast render`: one image of a volume.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <vector>

#include "annotate.hpp"
#include "cli_common.hpp"
#include "cli_parameters.hpp"
#include "model/orbit_view.hpp"
#include "model/session.hpp"

namespace tilecast::cli {

namespace {

struct RenderOptions {
  InputOptions input;
  DoseInputOptions dose;
  ParameterOptions parameters;
  int threads = 0;
  std::string trace;
  bool reference = false;
  std::string output;
  bool stats = false;
  bool quiet = false;
  int repeat = 0;  // 0: one frame; N: two warm-up frames, then N timed ones
  std::string session;  // a viewer's saved view
  bool annotate = false;
};

// A viewer's session replaces the camera, the transfer function and the settings it holds (the
// size too, unless --size was given), computed as the viewer and server compute them; the
// request is then checked again, as every other.
void applySession(const RenderOptions& o, const Volume& volume, FrameRequest& request, viewer::DoseDisplay& dose) {
  viewer::Session session;
  try {
    session = viewer::loadSession(o.session, volume.range());
    request.camera = viewer::cameraFor(volume.grid(), session.camera);
    if (session.tf) request.scene.primary().transferFunction = session.tf->build();
  } catch (const std::exception& e) {
    throw UsageError(std::string("--session: ") + e.what());
  }
  RenderSettings& s = request.settings;
  s.mode = session.settings.mode;
  s.shade = session.settings.shade;
  s.lighting = session.settings.lighting;
  s.qualityDb = session.settings.qualityDb;
  s.stepMm = session.settings.stepMm;
  s.preIntegrate = session.settings.preIntegrate;
  if (s.mode == BlendMode::Iso) s.isoValue = session.settings.isoValue;
  if (!o.parameters.has("size") && session.width > 0 && session.height > 0)
    request.size = {session.width, session.height};
  dose = session.dose;
  // The dose's look and the crop box, as the viewer sends them to a server.
  bool hasDose = false, hasStructures = false;
  for (const Field& f : request.scene.fields()) {
    hasDose = hasDose || f.kind == FieldKind::Dose;
    hasStructures = hasStructures || f.kind == FieldKind::Structure;
  }
  nlohmann::json fields = viewer::cropParams(session.crop, volume.grid());
  if (s.mode == BlendMode::Composite) fields.update(viewer::doseParams(session.dose, hasDose, hasStructures));
  try {
    FrameParameters p;
    p.settings = s;
    applyParameters(ParameterSet::fromJson(fields.dump(), ParameterRequest::Params), p);
    s = p.settings;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--session: ") + e.what());
  }
  try {
    validateRequest(request);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--session: ") + e.what());
  }
}

// The frames to time: two warm-up frames (they build the caches a long-running server keeps; the
// second builds what a frame builds only once its transfer function is asked for again, the voxel
// cells) and `repeat` timed ones, or the one frame.
struct Rendered {
  Image image;
  std::vector<FrameStats> timed;
};

Rendered renderFrames(const RenderOptions& o, const Scene& scene, const FrameRequest& request) {
  Rendered out;
  try {
    Engine engine(scene, EngineOptions{o.threads});
    constexpr int kWarmUp = 2;
    const int frames = o.repeat > 0 ? o.repeat + kWarmUp : 1;
    Progress progress("rendering", o.quiet);
    for (int i = 0; i < frames; ++i) {
      auto assembler = std::make_shared<ImageAssembler>(request.size, request.refinement, request.settings.background);
      RenderHandle frame = engine.render(request, assembler);
      // The bar counts the tile-levels delivered (the engine's progress) over all frames.
      while (!frame.waitForMs(100)) progress.update((i + frame.progress()) / frames);
      if (o.repeat == 0 || i >= kWarmUp) out.timed.push_back(frame.stats());
      if (i + 1 == frames) out.image = assembler->image();
    }
  } catch (const std::invalid_argument& e) {
    throwAsUsageError(e);
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The keys of --stats, the same for a normal and a reference render (a reference fills in what
// it knows; the engine's counters it has not got are 0).
nlohmann::ordered_json statsJson(const RenderOptions& o, const FrameRequest& request,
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
                              {"predicted_psnr_db", std::isinf(stats.predictedPsnrDb)
                                                        ? nlohmann::ordered_json()
                                                        : nlohmann::ordered_json(stats.predictedPsnrDb)},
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
                              {"layout", request.layout == VoxelLayout::Blocked ? "blocked" : "linear"},
                              {"input", o.input.input},
                              {"mode", toString(request.settings.mode)},
                              {"tf", request.scene.primary().transferFunction.name},
                              {"reference", o.reference}};
  j["render_ms_runs"] = ms;
  return j;
}

// Options that have no meaning for the reference renderer, which renders one way: double
// precision, its own step, no early termination, skipping, pre-integration or refinement.
void checkReferenceOptions(const RenderOptions& o) {
  if (!o.reference) return;
  if (o.repeat > 0) throw UsageError("--repeat: the reference renders once (drop --repeat or --reference)");
  if (!o.trace.empty()) throw UsageError("--trace: the reference renderer has no tile-level tasks to trace");
  for (const char* name : {"ert", "preintegrate", "skip", "macrocell", "levels", "tile", "scheduler", "layout", "blockSize"})
    if (o.parameters.has(name))
      throw UsageError("--" + std::string(findParameter(name)->option) +
                       ": has no meaning for --reference (it renders without early termination, skipping, "
                       "pre-integration or refinement)");
}

void run(const RenderOptions& o) {
  auto ext = std::filesystem::path(o.output).extension().string();
  if (ext != ".png" && ext != ".exr" && ext != ".tif" && ext != ".tiff")
    throw UsageError("-o: expected a .png, .exr or .tif file name, got '" + o.output + "'");
  if (o.repeat < 0) throw UsageError("--repeat: expected a count >= 0");
  if (o.threads < 0) throw UsageError("--threads: expected a count >= 0");
  checkReferenceOptions(o);
  o.parameters.given();  // reports a bad option before the volume is loaded

  auto volume = std::make_shared<const Volume>(o.input.load(o.quiet));
  Scene scene = Scene::single(volume);
  o.dose.addDose(scene, o.quiet);
  FrameParameters parameters;
  parameters.refinement = Refinement::fromLevels(1);  // render's default: the one-shot image
  parameters.settings.threads = o.threads;
  FrameRequest request = frameRequestFrom(o.parameters, parameters, scene);
  viewer::DoseDisplay dose;
  if (!o.session.empty()) applySession(o, *volume, request, dose);
  request.recordTrace = !o.trace.empty();
  if (o.reference) {
    // Double precision, a step <= 1/16 voxel, no early termination: slow, for error measurements.
    const auto start = std::chrono::steady_clock::now();
    Image ref;
    try {
      ref = renderReference(request.scene, request.camera, request.settings, request.size);
    } catch (const std::invalid_argument& e) {
      throwAsUsageError(e);
    }
    // Colour over the background, as every other output: the same kind of file as a normal render.
    writeImage(ref, o.output);
    if (o.stats) {
      FrameStats stats;
      stats.totalMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      stats.rays = std::uint64_t(request.size.width) * std::uint64_t(request.size.height);
      stats.threads = o.threads;
      printJson(statsJson(o, request, {stats}));
    }
    return;
  }
  Rendered rendered = renderFrames(o, request.scene, request);
  if (o.annotate) annotateImage(rendered.image, request.camera, volume->grid(), dose);
  writeImage(rendered.image, o.output);
  if (!o.trace.empty()) writeChromeTrace(rendered.timed.back(), o.trace, o.input.input);
  if (o.stats) printJson(statsJson(o, request, rendered.timed));
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render one image of a volume");
  o->input.addTo(*cmd);
  o->dose.addTo(*cmd);
  cmd->add_option("-o,--output", o->output, "Output image: .png, .exr (float) or .tif")->required();
  o->parameters.addTo(*cmd, {{"levels", "1"}});
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_option("--trace", o->trace, "Write every tile-level task to FILE.json (Chrome trace format)");
  cmd->add_flag("--reference", o->reference,
                "Reference render: double precision, step <= 1/16 voxel, exact TF, no early termination (use .exr)");
  cmd->add_option("--session", o->session,
                  "A viewer's saved session (JSON): its camera, transfer function and settings, and its size unless "
                  "--size is given");
  cmd->add_flag("--annotate", o->annotate, "Draw the viewer's orientation marker and dose colour bar into the image");
  cmd->add_flag("--stats", o->stats, "Print one JSON line of render statistics");
  cmd->add_option("--repeat", o->repeat,
                  "Render two warm-up frames, then N timed frames of the same view (--stats: render_ms is their median, "
                  "render_ms_runs each)");
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
