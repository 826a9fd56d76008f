// `tilecast view`: the interactive viewer's window, or with --headless a viewer without one, for
// scripts, tests and benchmarks.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "serve_command.hpp"
#include "tilecast/transport/subscriber.hpp"
#ifdef TILECAST_HAVE_VIEWER
#include "ui/viewer_window.hpp"
#endif

namespace tilecast::cli {

namespace {

struct ViewOptions {
  std::string endpoint;
  bool headless = false;
  double azimuth = NAN, elevation = NAN, zoom = NAN;
  std::string record, at = "100";
  double timeoutS = 30;
  std::string fill = "replicate";
  int hwm = 1000;
  std::string delivery = "auto";
  // The window's.
  std::string script, session, window = "1400x900";
  bool follow = false, noStats = false;
  int frames = 0;
  bool atGiven = false;
  bool next = false;  // headless: follow the next frame any viewer asks for
  std::string key, serverKey;  // CURVE: this viewer's secret certificate, the server's public one
};

// CURVE options from --key and --server-key (both or neither).
std::optional<transport::CurveClientOptions> curveOptions(const ViewOptions& o) {
  if (o.key.empty() && o.serverKey.empty()) return std::nullopt;
  if (o.key.empty() || o.serverKey.empty())
    throw UsageError(o.key.empty() ? "--server-key: needs --key (this viewer's NAME.key)"
                                   : "--key: needs --server-key (the server's NAME.pub)");
  transport::CurveClientOptions c;
  try {
    c.key = transport::readCurveCertificate(o.key);
    c.serverPublicKey = transport::readCurveCertificate(o.serverKey).publicKey;
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }
  if (c.key.secretKey.empty()) throw UsageError("--key: " + o.key + " holds no secret key (give NAME.key, not NAME.pub)");
  return c;
}

Image toImage(const transport::ProgressiveImage& p, transport::Fill fill) {
  Image img(p.width(), p.height());
  std::vector<std::uint8_t> px = p.rgba8(fill);
  for (std::size_t i = 0; i < px.size(); ++i) img.rgba[i] = float(px[i]) / 255.f;
  return img;
}

bool setsCamera(const ViewOptions& o) { return !std::isnan(o.azimuth) || !std::isnan(o.elevation) || !std::isnan(o.zoom); }

std::vector<double> parsePercents(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !(v > 0 && v <= 100))
      throw UsageError("--at: expected percentages in (0, 100] like 1,30,100, got '" + text + "'");
    out.push_back(v);
  }
  return out;
}

void runWindow(const ViewOptions& o) {
#ifdef TILECAST_HAVE_VIEWER
  if (!viewer::displayAvailable())
    throw std::runtime_error("no display to open the viewer's window on (DISPLAY is not set, or no X server answers): "
                             "use --headless, or run it under xvfb-run");
  viewer::WindowOptions w;
  w.endpoint = o.endpoint;
  w.script = o.script;
  w.session = o.session;
  w.follow = o.follow;
  w.fill = o.fill;
  w.receiveHighWaterMark = o.hwm;
  w.delivery = transport::parseDelivery(o.delivery);
  w.statistics = !o.noStats;
  w.quitAfterFrames = o.frames;
  w.scriptTimeoutS = o.timeoutS;
  w.azimuthDeg = o.azimuth;
  w.elevationDeg = o.elevation;
  w.zoom = o.zoom;
  w.curve = curveOptions(o);
  const ImageSize size = parseWindowSize(o.window, "--window");
  w.windowWidth = size.width;
  w.windowHeight = size.height;
  const int code = viewer::runViewerWindow(w);
  if (code != 0) throw std::runtime_error("the viewer's script failed (see above)");
#else
  (void)o;
  throw UsageError("this tilecast was built without the viewer's window (GLFW, OpenGL or Dear ImGui were missing: "
                   "run tools/install-deps.sh and build again): use --headless");
#endif
}

void printFrameStats(const transport::Subscriber& sub, bool complete);

void run(const ViewOptions& o) {
  if (!o.headless) return runWindow(o);
  const transport::Fill fill = o.fill == "bilinear" ? transport::Fill::Bilinear : transport::Fill::Replicate;
  std::vector<double> percents = parsePercents(o.at);
  if (o.atGiven && o.record.empty()) throw UsageError("--at: has no meaning without --record DIR");
  if (o.next && setsCamera(o)) throw UsageError("--next: follows a frame another viewer asks for; it conflicts with "
                                                "--azimuth, --elevation and --zoom");
  transport::SubscriberOptions so;
  so.controlEndpoint = o.endpoint;
  so.clientName = "tilecast view";
  so.receiveHighWaterMark = o.hwm;
  so.delivery = transport::parseDelivery(o.delivery);
  so.curve = curveOptions(o);
  // Neither the camera's frame nor --next's is the one on the server now.
  so.snapshotOnJoin = !setsCamera(o) && !o.next;
  if (!o.record.empty()) std::filesystem::create_directories(o.record);
  std::unique_ptr<transport::Subscriber> connected;
  try {
    connected = std::make_unique<transport::Subscriber>(so);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("ENDPOINT: ") + e.what());
  }
  transport::Subscriber& sub = *connected;
  nlohmann::json welcome = nlohmann::json::parse(sub.welcome());
  std::uint64_t epoch = welcome.value("epoch", std::uint64_t(0));

  // Saves a PNG the first time each asked-for fraction of the target frame's pixels is known.
  // The callback runs on the network thread only, so its own state needs no lock.
  auto saved = std::make_shared<std::vector<bool>>(percents.size(), false);
  auto savedEpoch = std::make_shared<std::uint64_t>(0);
  auto target = std::make_shared<std::atomic<std::uint64_t>>(epoch);
  if (!o.record.empty()) {
    sub.onUpdate([=, record = o.record](const transport::ProgressiveImage& img) {
      if (img.epoch() < target->load()) return;
      if (img.epoch() != *savedEpoch) {
        *savedEpoch = img.epoch();
        saved->assign(percents.size(), false);
      }
      for (std::size_t i = 0; i < percents.size(); ++i) {
        if ((*saved)[i] || img.fractionKnown() * 100 < percents[i]) continue;
        (*saved)[i] = true;
        char name[64];
        std::snprintf(name, sizeof name, "frame-%llu-%03g.png", (unsigned long long)img.epoch(), percents[i]);
        writeImage(toImage(img, fill), std::filesystem::path(record) / name);
      }
    });
  }
  if (o.next) {
    // Waiting for a newer frame than the welcome's: say when we are in, for scripts that then
    // change the camera elsewhere.
    ++epoch;
    printJson({{"joined", epoch - 1}});
  }
  if (setsCamera(o)) {
    nlohmann::json req = {{"type", "set_camera"}};
    if (!std::isnan(o.azimuth)) req["azimuth"] = o.azimuth;
    if (!std::isnan(o.elevation)) req["elevation"] = o.elevation;
    if (!std::isnan(o.zoom)) req["zoom"] = o.zoom;
    target->store(UINT64_MAX);  // record nothing until we know the new frame's epoch
    // On a slow link the reply may wait behind tiles in flight: say so, and wait on (bounded by
    // --timeout) rather than give up.
    auto waiting = [&](double ms) {
      const double rate = sub.stats().linkBytesPerSecond;
      std::fprintf(stderr, "tilecast view: no reply to set_camera after %.0f s; still waiting%s\n", ms / 1000,
                   rate > 0 ? (" (the link measured " + std::to_string(long(rate / 1000)) + " KB/s)").c_str() : "");
    };
    nlohmann::json reply =
        nlohmann::json::parse(sub.request(req.dump(), o.timeoutS * 1000, [&](double ms) {
          if (ms >= 2999 && long(ms / 1000) % 3 == 0) waiting(ms);  // every 3 s
        }), nullptr, false);
    if (!reply.is_object() || reply.value("type", "") != "ok")
      throw std::runtime_error("the server refused the camera: " + reply.dump());
    epoch = reply["epoch"].get<std::uint64_t>();
    target->store(epoch);
  }
  // One frame, or with --next --frames N the next N new frames, a statistics line each.
  const int frames = o.next ? std::max(1, o.frames) : 1;
  for (int n = 0; n < frames; ++n) {
    const bool complete = sub.waitForComplete(epoch, o.timeoutS * 1000);
    printFrameStats(sub, complete);
    if (!complete) throw std::runtime_error("the frame did not complete within " + std::to_string(o.timeoutS) + " s");
    epoch = sub.image().epoch() + 1;
  }
}

void printFrameStats(const transport::Subscriber& sub, bool complete) {
  transport::SubscriberStats st = sub.stats();
  transport::ProgressiveImage img = sub.image();
  printJson({{"epoch", img.epoch()},
             {"complete", complete},
             {"fraction", img.fractionKnown()},
             {"first_pixel_ms", st.frame.firstPixelMs},
             {"pixels30_ms", st.frame.pixels30Ms},
             {"complete_ms", st.frame.completeMs},
             {"requested_unix_ms", st.frame.requestedUnixMs},
             {"complete_unix_ms", st.frame.completeUnixMs},
             {"messages", st.frame.messages},
             {"bytes", st.frame.bytes},
             {"raw_bytes", st.frame.rawBytes},
             {"compression_ratio", st.frame.compressionRatio()},
             {"delivery", st.fetching ? "fetch" : "stream"},
             {"fetches", st.fetches},
             {"link_bytes_per_s", st.linkBytesPerSecond},
             {"round_trip_ms", st.roundTripMs},
             {"fetches_at_once", st.fetchesAtOnce},
             {"gaps", st.gaps},
             {"snapshots", st.snapshots},
             {"malformed", st.malformed}});
}

}  // namespace

void addViewCommand(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* cmd = app.add_subcommand("view", "Follow a server's frames as a viewer");
  cmd->add_option("ENDPOINT", o->endpoint, "The server's control endpoint, e.g. tcp://127.0.0.1:5555")->required();
  cmd->add_flag("--headless", o->headless, "No window: save images and print statistics");
  cmd->add_option("--azimuth", o->azimuth, "Set the camera azimuth first");
  cmd->add_option("--elevation", o->elevation, "Set the camera elevation first");
  cmd->add_option("--zoom", o->zoom, "Set the zoom first");
  cmd->add_option("--record", o->record, "Save PNGs of the frame into this folder");
  cmd->add_flag("--next", o->next,
                "Headless: follow the next new frame (one another viewer asks for); prints {\"joined\": EPOCH} once in");
  cmd->add_option("--at", o->at, "... when these percentages of its pixels have arrived")
      ->capture_default_str()
      ->each([o](const std::string&) { o->atGiven = true; });
  cmd->add_option("--key", o->key, "CURVE: this viewer's secret certificate (NAME.key from tilecast keygen)");
  cmd->add_option("--server-key", o->serverKey, "CURVE: the server's public certificate (NAME.pub)");
  cmd->add_option("--fill", o->fill, "Missing pixels: replicate or bilinear")
      ->check(CLI::IsMember({"replicate", "bilinear"}))
      ->capture_default_str();
  cmd->add_option("--timeout", o->timeoutS,
                  "Seconds to wait for the complete frame (a script's wait-complete, and for a server before its first command)")
      ->capture_default_str();
  cmd->add_option("--hwm", o->hwm, "SUB high-water mark in messages")->capture_default_str();
  cmd->add_option("--delivery", o->delivery,
                  "How tiles come: stream (the server's PUB stream), fetch (asked for at this viewer's link rate, "
                  "coarse first) or auto (fetch, then the stream once a frame came fast)")
      ->check(CLI::IsMember({"stream", "fetch", "auto"}))
      ->capture_default_str();
  cmd->add_option("--script", o->script,
                  "Window: run these commands (camera, orbit, zoom, pan, drag, tf, mode, overlay, wait, wait-complete, "
                  "save-frame, screenshot, stats, session-save, session-load, quit), one a line");
  cmd->add_option("--session", o->session, "Window: load this session once connected");
  cmd->add_flag("--follow", o->follow, "Window: follow the frames that arrive; never send the camera");
  cmd->add_option("--window", o->window, "Window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_flag("--no-stats", o->noStats, "Window: start with the statistics overlay hidden");
  cmd->add_option("--frames", o->frames,
                  "Window: close after this many complete frames were shown; headless with --next: follow this many "
                  "new frames, a statistics line each");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
