// `tilecast demo`: the render server on the default scene and a viewer of it, in one command:
// the window when there is a display (and the viewer was built), else the headless viewer,
// which saves each complete frame as a PNG while the camera turns.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "cli_parameters.hpp"
#include "serve_command.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"
#ifdef TILECAST_HAVE_VIEWER
#include "ui/viewer_window.hpp"
#endif

namespace tilecast::cli {

namespace {

struct DemoOptions {
  InputOptions input;
  DoseInputOptions dose;
  std::string bind = "tcp://127.0.0.1:5555";
  std::string size = "512x512";
  int levels = 5;
  int frames = 0;  // 0: until the window is closed (or Ctrl-C)
  double stepDeg = 30;
  bool headless = false;
  std::string out = "demo-frames";
  std::string window = "1400x900";
  bool quiet = false;
};

// What the demo shows: INPUT with its default transfer function and --dose FILE (none for
// --dose none); for the built-in head (the default scene) with no --dose, the built-in plan of
// seven beams on the same head, seen through the ct-glass preset so that the dose inside shows.
Scene demoScene(const DemoOptions& o, const std::shared_ptr<const Volume>& volume) {
  DoseInputOptions dose = o.dose;
  constexpr std::string_view kHead = "phantom:shepp-logan";
  const bool builtInPlan = dose.dose.empty() && o.input.input.starts_with(kHead);
  if (dose.dose == "none") dose.dose.clear();
  if (builtInPlan) dose.dose = "phantom:head-dose" + o.input.input.substr(kHead.size());  // the same size
  Scene scene = Scene::single(volume, builtInPlan ? presetTransferFunction("ct-glass", volume->range(),
                                                                           guessHuOffset(*volume))
                                                  : defaultTransferFunction(*volume));
  dose.addDose(scene, o.quiet);
  return scene;
}

// The server on its own thread for the demo's lifetime.
class DemoServer {
 public:
  explicit DemoServer(const DemoOptions& o) {
    transport::ServerOptions s;
    s.controlEndpoint = o.bind;
    if (s.controlEndpoint.size() > 2 && s.controlEndpoint.ends_with(":0")) s.controlEndpoint.back() = '*';
    // The frame's size and levels are parameters of the one table, checked as serve checks them.
    try {
      ParameterSet given;
      given.setText("size", o.size);
      given.setText("levels", std::to_string(o.levels));
      applyParameters(given, s.initial);
    } catch (const std::invalid_argument& e) {
      throwAsUsageError(e);
    }
    auto volume = std::make_shared<const Volume>(o.input.load(o.quiet));
    m_server = std::make_unique<transport::Server>(demoScene(o, volume), s);
    m_thread = std::thread([this] { m_server->run(); });
  }
  ~DemoServer() {
    m_server->stop();
    m_thread.join();
  }
  std::string endpoint() const { return m_server->controlEndpoint(); }

 private:
  std::unique_ptr<transport::Server> m_server;
  std::thread m_thread;
};

// Turns the camera by stepDeg after each complete frame and saves it, `frames` times (0: for
// ever, files named by azimuth so at most 360 / step of them).
void runHeadless(const DemoOptions& o, const std::string& endpoint) {
  std::filesystem::create_directories(o.out);
  transport::SubscriberOptions so;
  so.controlEndpoint = endpoint;
  so.clientName = "tilecast demo";
  transport::Subscriber sub(so);
  std::fprintf(stderr, "tilecast demo: no window (%s); saving frames into %s/\n",
               o.headless ? "--headless" : "no display, or built without the viewer", o.out.c_str());
  for (int i = 0; o.frames == 0 || i < o.frames; ++i) {
    const double azimuth = std::fmod(i * o.stepDeg, 360.0);
    const std::uint64_t epoch = sub.setCamera(azimuth, 10, 1.3);
    if (!sub.waitForComplete(epoch, 60000)) throw std::runtime_error("demo: a frame did not complete within 60 s");
    const transport::ProgressiveImage img = sub.image();
    Image out(img.width(), img.height());
    const std::vector<std::uint8_t> px = img.rgba8();
    for (std::size_t k = 0; k < px.size(); ++k) out.rgba[k] = float(px[k]) / 255.f;
    char name[64];
    std::snprintf(name, sizeof name, "frame-az%03d.png", int(azimuth));
    writeImage(out, std::filesystem::path(o.out) / name);
    const transport::SubscriberStats st = sub.stats();
    printJson({{"frame", i + 1}, {"file", (std::filesystem::path(o.out) / name).string()}, {"epoch", img.epoch()},
               {"first_pixel_ms", st.frame.firstPixelMs}, {"complete_ms", st.frame.completeMs},
               {"bytes", st.frame.bytes}});
  }
}

void run(const DemoOptions& o) {
  if (o.frames < 0) throw UsageError("--frames: expected a count >= 0");
  DemoServer server(o);
  if (!o.quiet) std::fprintf(stderr, "tilecast demo: serving %s on %s\n", o.input.input.c_str(), server.endpoint().c_str());
#ifdef TILECAST_HAVE_VIEWER
  if (!o.headless && viewer::displayAvailable()) {
    viewer::WindowOptions w;
    w.endpoint = server.endpoint();
    w.quitAfterFrames = o.frames;
    w.turntable = o.frames > 0;  // frames to count: the camera turns after each one
    w.turntableStepDeg = o.stepDeg;
    const ImageSize size = parseWindowSize(o.window, "--window");
    w.windowWidth = size.width;
    w.windowHeight = size.height;
    if (viewer::runViewerWindow(w) != 0) throw std::runtime_error("the viewer failed (see above)");
    return;
  }
#endif
  runHeadless(o, server.endpoint());
}

}  // namespace

void addDemoCommand(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Serve a volume and view it: the window if there is a display, else PNGs of a turning camera");
  o->input.input = "phantom:shepp-logan";
  o->input.addTo(*cmd);
  cmd->get_option("INPUT")->required(false)->capture_default_str();
  o->dose.addTo(*cmd);
  cmd->get_option("--dose")->description(
      "Dose volume in Gy drawn over INPUT (none: no dose; default: the built-in seven-beam plan for the built-in "
      "head, else none)");
  cmd->add_option("--frames", o->frames, "Stop after this many complete frames, the camera turning after each (0: run until closed)")
      ->capture_default_str();
  cmd->add_option("--step", o->stepDeg, "Degrees the camera turns between frames")->capture_default_str();
  cmd->add_flag("--headless", o->headless, "No window even with a display: save PNGs");
  cmd->add_option("--out", o->out, "Headless: folder for the PNGs")->capture_default_str();
  cmd->add_option("--bind", o->bind, "The server's control endpoint; port 0 picks a free one")->capture_default_str();
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--levels", o->levels, "Refinement levels")->capture_default_str();
  cmd->add_option("--window", o->window, "Window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "No progress output");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
