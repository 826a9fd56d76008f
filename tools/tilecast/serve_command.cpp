// `tilecast serve`: the render server (docs/PROTOCOL.md).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "serve_command.hpp"
#include "tilecast/transport/server.hpp"

namespace tilecast::cli {

namespace {

struct ServeOptions {
  InputOptions input;
  std::string bind = "tcp://127.0.0.1:5555", pub;
  std::string size = "512x512";
  int levels = 5;
  std::string tf = "auto", mode = "composite", scheduler = "flowgraph";
  std::string codec = "lz4", format = "rgba8";
  int zstdLevel = 3;
  std::size_t batchBytes = 64 * 1024;
  double batchMs = 2;
  int hwm = 1000;
  double linkBytesPerSecond = 0, linkLatencyMs = 0;
  bool noOverlap = false;
  int threads = 0;
  double azimuth = 0, elevation = 0, zoom = 1.3;
  bool quiet = false;
};

std::atomic<transport::Server*> gServer{nullptr};

extern "C" void stopServer(int) {
  // Only an atomic load and store: safe in a signal handler.
  if (transport::Server* s = gServer.load()) s->stop();
}

// "tcp://host:0" asks for an ephemeral port, as "tcp://host:*" does in ZeroMQ.
std::string ephemeral(std::string endpoint) {
  if (endpoint.size() > 2 && endpoint.compare(endpoint.size() - 2, 2, ":0") == 0) endpoint.back() = '*';
  return endpoint;
}

void run(const ServeOptions& o) {
  transport::ServerOptions s;
  s.controlEndpoint = ephemeral(o.bind);
  s.pubEndpoint = o.pub.empty() ? "" : ephemeral(o.pub);
  s.threads = o.threads;
  s.azimuthDeg = o.azimuth;
  s.elevationDeg = o.elevation;
  s.zoom = o.zoom;
  try {
    s.publisher.encode.codec = transport::parseCodec(o.codec);
    s.initial.scheduler = parseScheduler(o.scheduler);
    s.initial.refinement = Refinement::fromLevels(o.levels);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  s.publisher.encode.format = o.format == "rgba32f" ? transport::PixelFormat::RgbaF32 : transport::PixelFormat::Rgba8;
  s.publisher.encode.zstdLevel = o.zstdLevel;
  s.publisher.maxBatchBytes = o.batchBytes;
  s.publisher.maxBatchDelayMs = o.batchMs;
  s.publisher.sendHighWaterMark = o.hwm;
  s.publisher.link = {o.linkBytesPerSecond, o.linkLatencyMs};
  s.publisher.holdUntilComplete = o.noOverlap;
  s.initial.size = parseSize(o.size, "--size");
  s.initial.settings.mode = parseBlendMode(o.mode);  // CLI11 has checked the name

  auto volume = std::make_shared<const Volume>(o.input.load(o.quiet));
  if (s.initial.settings.mode == BlendMode::Iso) s.initial.settings.isoValue = defaultIsoValue(*volume);
  std::unique_ptr<transport::Server> server;
  try {
    server = std::make_unique<transport::Server>(Scene::single(volume, chooseTransferFunction(o.tf, "auto", *volume)), s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  gServer.store(server.get());
  std::signal(SIGINT, stopServer);
  std::signal(SIGTERM, stopServer);
  // One line a script can read to find the ephemeral ports.
  printJson({{"control", server->controlEndpoint()}, {"pub", server->pubEndpoint()}});
  server->run();
  gServer.store(nullptr);
  auto st = server->stats();
  if (!o.quiet)
    std::fprintf(stderr, "tilecast serve: stopped after %llu frames, %llu requests (%llu errors)\n",
                 (unsigned long long)st.frames, (unsigned long long)st.requests, (unsigned long long)st.errors);
}

}  // namespace

void addServeCommand(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* cmd = app.add_subcommand("serve", "Serve progressive frames of a volume to remote viewers");
  o->input.addTo(*cmd);
  cmd->add_option("--bind", o->bind, "Control (ROUTER) endpoint; port 0 or * picks a free port")->capture_default_str();
  cmd->add_option("--pub", o->pub, "Tile (PUB) endpoint (default: the control port + 1)");
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--levels", o->levels, "Refinement levels (tiles of 2^(L-1) pixels)")->capture_default_str();
  cmd->add_option("--tf", o->tf, "Transfer function preset or .json file")->capture_default_str();
  cmd->add_option("--mode", o->mode, "composite, mip, minip, average, xray or iso")
      ->check(CLI::IsMember({"composite", "mip", "minip", "average", "xray", "iso"}))
      ->capture_default_str();
  cmd->add_option("--scheduler", o->scheduler, "flowgraph, queues or levels")
      ->check(CLI::IsMember({"flowgraph", "queues", "levels"}))
      ->capture_default_str();
  cmd->add_option("--codec", o->codec, "Tile compression: none, lz4 or zstd")
      ->check(CLI::IsMember({"none", "lz4", "zstd"}))
      ->capture_default_str();
  cmd->add_option("--zstd-level", o->zstdLevel, "zstd level 1..19")->capture_default_str();
  cmd->add_option("--format", o->format, "Pixel format: rgba8 or rgba32f")
      ->check(CLI::IsMember({"rgba8", "rgba32f"}))
      ->capture_default_str();
  cmd->add_option("--batch-bytes", o->batchBytes, "Send a message once it holds this many bytes (0: one per tile-level)")
      ->capture_default_str();
  cmd->add_option("--batch-ms", o->batchMs, "... or once its first tile-level waited this long")->capture_default_str();
  cmd->add_option("--hwm", o->hwm, "PUB high-water mark in messages")->capture_default_str();
  cmd->add_option("--link-bps", o->linkBytesPerSecond, "Emulate a link of this many bytes/s (0: off)");
  cmd->add_option("--link-latency-ms", o->linkLatencyMs, "Emulated delay per message");
  cmd->add_flag("--no-overlap", o->noOverlap, "Baseline: send each frame as one message once it is rendered");
  cmd->add_option("--threads", o->threads, "Render threads (0: all cores)")->capture_default_str();
  cmd->add_option("--azimuth", o->azimuth, "Initial camera azimuth")->capture_default_str();
  cmd->add_option("--elevation", o->elevation, "Initial camera elevation")->capture_default_str();
  cmd->add_option("--zoom", o->zoom, "Initial zoom")->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "No progress or closing message");
  cmd->callback([o] { run(*o); });
}

}  // namespace tilecast::cli
