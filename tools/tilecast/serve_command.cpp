// `tilecast serve`: the render server (docs/PROTOCOL.md), and `tilecast keygen` for its keys.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "cli_parameters.hpp"
#include "serve_command.hpp"
#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/server.hpp"

namespace tilecast::cli {

namespace {

struct ServeOptions {
  InputOptions input;
  DoseInputOptions dose;
  ParameterOptions parameters;
  std::string bind = "tcp://127.0.0.1:5555", pub, advertise;
  std::string key, allow;
  bool insecure = false;
  std::string codec = "lz4", format = "rgba8";
  int zstdLevel = 3;
  std::size_t batchBytes = 64 * 1024;
  double batchMs = 2, batchLaterMs = 8;
  int hwm = 1000;
  bool noOverlap = false;
  int threads = 0;
  bool quiet = false;
};

std::atomic<transport::Server*> gServer{nullptr};

extern "C" void stopServer(int) {
  // Only an atomic load and store: safe in a signal handler.
  if (transport::Server* s = gServer.load()) s->stop();
}

extern "C" void reloadKeys(int) {
  if (transport::Server* s = gServer.load()) s->reloadAllowList();
}

// "tcp://host:0" asks for an ephemeral port, as "tcp://host:*" does in ZeroMQ.
std::string ephemeral(std::string endpoint) {
  if (endpoint.size() > 2 && endpoint.compare(endpoint.size() - 2, 2, ":0") == 0) endpoint.back() = '*';
  return endpoint;
}

void configureSecurity(const ServeOptions& o, transport::ServerOptions& s) {
  if (o.key.empty() != o.allow.empty())
    throw UsageError(o.key.empty() ? "--allow: needs --key (the server's own key pair, from tilecast keygen)"
                                   : "--key: needs --allow DIR (the public keys of the viewers to admit)");
  if (!o.key.empty() && o.insecure) throw UsageError("--insecure: has no meaning with --key");
  s.insecure = o.insecure;
  if (o.key.empty()) return;
  if (!transport::curveAvailable()) throw UsageError("--key: this ZeroMQ library was built without CURVE");
  transport::CurveServerOptions curve;
  try {
    curve.key = transport::readCurveCertificate(o.key);
  } catch (const std::exception& e) {
    throw UsageError(std::string("--key: ") + e.what());
  }
  if (curve.key.secretKey.empty()) throw UsageError("--key: " + o.key + " holds no secret key (give NAME.key, not NAME.pub)");
  curve.allowDirectory = o.allow;
  s.curve = curve;
}

void printFrame(const transport::ServerFrameReport& r) {
  std::fprintf(stderr, "frame %llu: %dx%d, %.1f ms render, %.1f kB in %llu messages, %d viewer%s%s\n",
               (unsigned long long)r.epoch, r.width, r.height, r.renderMs, double(r.bytes) / 1000,
               (unsigned long long)r.messages, r.viewers, r.viewers == 1 ? "" : "s", r.cancelled ? " (superseded)" : "");
}

void run(const ServeOptions& o) {
  transport::ServerOptions s;
  s.controlEndpoint = ephemeral(o.bind);
  s.pubEndpoint = o.pub.empty() ? "" : ephemeral(o.pub);
  s.advertiseHost = o.advertise;
  s.threads = o.threads;
  configureSecurity(o, s);
  try {
    s.publisher.encode.codec = transport::parseCodec(o.codec);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--codec: ") + e.what());
  }
  s.publisher.encode.format = o.format == "rgba32f" ? transport::PixelFormat::RgbaF32 : transport::PixelFormat::Rgba8;
  s.publisher.encode.zstdLevel = o.zstdLevel;
  s.publisher.maxBatchBytes = o.batchBytes;
  s.publisher.maxBatchDelayMs = o.batchMs;
  s.publisher.laterBatchDelayMs = o.batchLaterMs;
  s.publisher.sendHighWaterMark = o.hwm;
  s.publisher.holdUntilComplete = o.noOverlap;
  if (!o.quiet) {
    s.onFrame = printFrame;
    s.onNotice = [](const std::string& text) { std::fprintf(stderr, "tilecast serve: %s\n", text.c_str()); };
  }
  // Every parameter is checked before the volume is read (the rest once it is).
  const ParameterSet given = o.parameters.given();

  auto volume = std::make_shared<const Volume>(o.input.load(o.quiet));
  Scene scene = Scene::single(volume);
  o.dose.addDose(scene, o.quiet);
  std::unique_ptr<transport::Server> server;
  try {
    applyParameters(given, s.initial);
    server = std::make_unique<transport::Server>(std::move(scene), s);
  } catch (const std::invalid_argument& e) {
    throwAsUsageError(e);
  }
  gServer.store(server.get());
  std::signal(SIGINT, stopServer);
  std::signal(SIGTERM, stopServer);
  std::signal(SIGHUP, reloadKeys);
  // One line a script can read to find the ephemeral ports.
  printJson({{"control", server->controlEndpoint()}, {"pub", server->pubEndpoint()}});
  if (!o.quiet)
    std::fprintf(stderr,
                 "tilecast serve: control %s, tiles %s, %s; Ctrl-C (SIGINT) or SIGTERM stops%s\n",
                 server->controlEndpoint().c_str(), server->pubEndpoint().c_str(),
                 s.curve ? ("CURVE on, " + std::to_string(server->stats().allowedKeys) + " allowed keys").c_str()
                         : "no encryption",
                 s.curve ? ", SIGHUP re-reads --allow" : "");
  server->run();
  gServer.store(nullptr);
  const auto st = server->stats();
  if (!o.quiet)
    std::fprintf(stderr, "tilecast serve: stopped after %llu frames, %llu requests (%llu errors)\n",
                 (unsigned long long)st.frames, (unsigned long long)st.requests, (unsigned long long)st.errors);
}

void runKeygen(const std::string& name) {
  if (name.empty()) throw UsageError("NAME: expected a file name stem, e.g. server");
  try {
    transport::writeCurveCertificates(name, transport::generateCurveKeyPair());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("keygen: ") + e.what());
  }
  std::printf("%s.key (secret: keep it, mode 0600) and %s.pub (public: give it to the other side)\n", name.c_str(),
              name.c_str());
}

}  // namespace

void addServeCommand(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* cmd = app.add_subcommand("serve", "Serve progressive frames of a volume to remote viewers");
  o->input.addTo(*cmd);
  o->dose.addTo(*cmd);
  o->parameters.addTo(*cmd);
  auto* net = cmd->add_option_group("Network and security");
  net->add_option("--bind", o->bind, "Control (ROUTER) endpoint; port 0 or * picks a free port")->capture_default_str();
  net->add_option("--pub", o->pub, "Tile (PUB) endpoint (default: the control port + 1)");
  net->add_option("--advertise", o->advertise,
                  "Host viewers reach this machine by, put into the tile endpoint the server advertises (needed "
                  "with a wildcard bind such as tcp://0.0.0.0:P)");
  net->add_option("--key", o->key, "CURVE: this server's secret certificate (NAME.key from tilecast keygen)");
  net->add_option("--allow", o->allow, "CURVE: a folder of viewers' public certificates (*.pub) to admit; SIGHUP re-reads it");
  net->add_flag("--insecure", o->insecure, "Allow a non-loopback bind without --key: anyone who reaches it can drive the server");
  auto* wire = cmd->add_option_group("Publishing");
  wire->add_option("--codec", o->codec, "Tile compression: none, lz4 or zstd")
      ->check(CLI::IsMember({"none", "lz4", "zstd"}))
      ->capture_default_str();
  wire->add_option("--zstd-level", o->zstdLevel, "zstd level 1..19")->check(CLI::Range(1, 19))->capture_default_str();
  wire->add_option("--format", o->format, "Pixel format: rgba8 or rgba32f")
      ->check(CLI::IsMember({"rgba8", "rgba32f"}))
      ->capture_default_str();
  wire->add_option("--batch-bytes", o->batchBytes, "Send a message once it holds this many bytes (0: one per tile-level)")
      ->capture_default_str();
  wire->add_option("--batch-ms", o->batchMs, "... or, a frame's first message, once its first tile-level waited this long")
      ->check(CLI::Range(0.0, 10000.0))
      ->capture_default_str();
  wire->add_option("--batch-later-ms", o->batchLaterMs, "... and the frame's later messages, this long")
      ->check(CLI::Range(0.0, 10000.0))
      ->capture_default_str();
  wire->add_option("--hwm", o->hwm, "PUB high-water mark in messages")->check(CLI::Range(1, 1000000))->capture_default_str();
  wire->add_flag("--no-overlap", o->noOverlap, "Baseline: send each frame as one message once it is rendered");
  cmd->add_option("--threads", o->threads, "Render threads (0: all cores)")->check(CLI::Range(0, 4096))->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "No progress, per-frame or closing messages");
  cmd->callback([o] { run(*o); });

  auto name = std::make_shared<std::string>();
  CLI::App* keygen = app.add_subcommand("keygen", "Make a CURVE key pair: NAME.key (secret, mode 0600) and NAME.pub");
  keygen->add_option("NAME", *name, "File name stem, e.g. server or viewer-alice")->required();
  keygen->callback([name] { runKeygen(*name); });
}

}  // namespace tilecast::cli
