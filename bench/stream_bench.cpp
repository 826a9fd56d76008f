// Response time of the render server as its viewers see it: overlapped progressive output versus
// "render everything, then send one packet", on loopback, with 1, 4 and 16 viewers; and the bytes
// and messages a frame costs for each codec and batching setting. Slow links are measured through
// the real server and viewer over a link the kernel shapes: bench/link/shaped_link.py.
//
// Usage (run on a quiet machine; the data folder defaults to the one beside the repo):
//   tilecast_bench_stream [--reps N] [--csv PREFIX] [--quick] [--curve]
// --curve encrypts both sockets (CURVE, keys made for the run, the viewers on the allow list).
// Writes PREFIX-response.csv, PREFIX-curves.csv (fraction of pixels vs time, for the plots) and
// PREFIX-bytes.csv; bench/plot_stream.py draws them.
//
// Every case runs an in-process server on loopback ephemeral ports and in-process viewers
// (transport::Subscriber). Time starts when viewer 0 sends set_camera and is read on each viewer's
// network thread as its image changes. Medians over the repetitions; the camera azimuth changes
// every repetition.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <unistd.h>

#include "bench_machine.hpp"
#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tilecast;
using namespace tilecast::transport;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// −1 marks "never happened", as in the per-viewer times.
double median(std::vector<double> v) { return bench::median(std::move(v), -1); }

std::shared_ptr<const Volume> loadScene(std::string& name) {
  fs::path file = bench::dataFolder() / "ct-head/CThead_256x256x113_int16_BE.raw.nhdr";
  if (fs::exists(file)) {
    name = "CT head " + file.string();
    return std::make_shared<const Volume>(loadVolume(file));
  }
  std::fprintf(stderr, "CT head not found at %s: measuring the Shepp-Logan phantom\n", file.string().c_str());
  name = "phantom:shepp-logan:256 (CT head not found)";
  return std::make_shared<const Volume>(makePhantom("shepp-logan", 256));
}

// What every case serves, and the CURVE keys of its viewers (--curve).
Scene gScene;
std::optional<CurveClientOptions> gClientCurve;

struct Link {
  const char* name;
  double bytesPerSecond;
};

// One viewer's view of one frame: when it had its first pixel, 30 %, all; and the curve.
struct ViewerTimes {
  double firstMs = -1, p30Ms = -1, completeMs = -1;
  std::vector<std::pair<double, double>> curve;  // (ms, fraction)
};

struct CaseResult {
  std::vector<ViewerTimes> viewers;
  std::uint64_t messages = 0, bytes = 0, rawBytes = 0;
};

// Runs one frame request against a fresh server and `viewers` viewers, returns their times.
CaseResult runCase(const ServerOptions& base, int viewers, double azimuth,
                   double timeoutMs) {
  ServerOptions o = base;
  o.controlEndpoint = "tcp://127.0.0.1:*";
  Server server(gScene, o);
  std::thread serving([&] { server.run(); });
  CaseResult result;
  {
    // Declared before the viewers, so it outlives their network threads.
    std::vector<ViewerTimes> times(static_cast<std::size_t>(viewers));
    std::mutex mutex;
    std::atomic<std::uint64_t> target{UINT64_MAX};
    Clock::time_point t0;
    std::vector<std::unique_ptr<Subscriber>> subs;
    for (int i = 0; i < viewers; ++i) {
      SubscriberOptions so;
      so.controlEndpoint = server.controlEndpoint();
      // Settled viewers on loopback lose nothing: the idle repair is off, so that no snapshot
      // adds to what is measured.
      so.idleRepairMs = 1e9;
      so.curve = gClientCurve;
      subs.push_back(std::make_unique<Subscriber>(so));
    }
    // Let the first frame finish everywhere, so the measured one starts from a settled state.
    for (auto& s : subs) s->waitForComplete(1, timeoutMs);
    for (int i = 0; i < viewers; ++i) {
      subs[std::size_t(i)]->onUpdate([&, i](const ProgressiveImage& img) {
        if (img.epoch() < target.load()) return;
        const double ms = msSince(t0), f = img.fractionKnown();
        std::lock_guard lock(mutex);
        ViewerTimes& v = times[std::size_t(i)];
        if (v.firstMs < 0 && f > 0) v.firstMs = ms;
        if (v.p30Ms < 0 && f >= 0.3) v.p30Ms = ms;
        if (v.completeMs < 0 && img.complete()) v.completeMs = ms;
        v.curve.emplace_back(ms, f);
      });
    }
    t0 = Clock::now();
    target.store(subs[0]->setCamera(azimuth, 15, 1.3));
    for (auto& s : subs) s->waitForComplete(target.load(), timeoutMs);
    for (auto& s : subs) s->onUpdate(nullptr);
    result.viewers = times;
    SubscriberStats st = subs[0]->stats();
    result.messages = st.frame.messages;
    result.bytes = st.frame.bytes;
    result.rawBytes = st.frame.rawBytes;
  }
  server.stop();
  serving.join();
  return result;
}

// The engine alone: a frame rendered to a sink that does nothing.
double renderOnlyMs(const std::shared_ptr<const Volume>& volume, const FrameRequest& base, int reps) {
  struct Null : TileSink {
    void deliver(const TileLevel&) override {}
  };
  Engine engine(base.scene);
  std::vector<double> ms;
  for (int r = 0; r <= reps; ++r) {
    FrameRequest req = base;
    req.camera = Camera::orbit(volume->grid(), 20.0 + r * 7, 15, 1.3);
    RenderHandle h = engine.render(req, std::make_shared<Null>());
    h.wait();
    if (r > 0) ms.push_back(h.stats().totalMs);  // the first is a warm-up
  }
  return median(ms);
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 3;
  std::string prefix = "stream";
  bool quick = false, curve = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--csv" && i + 1 < argc) prefix = argv[++i];
    else if (a == "--quick") quick = true;
    else if (a == "--curve") curve = true;
    else {
      std::fprintf(stderr, "usage: tilecast_bench_stream [--reps N] [--csv PREFIX] [--quick] [--curve]\n");
      return 2;
    }
  }
  std::string scene;
  auto volume = loadScene(scene);
  const ImageSize size = quick ? ImageSize{256, 256} : ImageSize{512, 512};
  ServerOptions base;
  base.initial.size = size;
  base.initial.refinement = Refinement::fromLevels(5);  // the paper's 5 levels: 16-pixel tiles
  gScene = Scene::single(volume, presetTransferFunction("ct-bone", volume->range(), guessHuOffset(*volume)));
  base.initial.view.elevationDeg = 15;
  if (curve) {
    // Keys for this run only, in a temporary folder: the server's pair, the viewers' pair on its list.
    const fs::path dir = fs::temp_directory_path() / ("tilecast-bench-keys-" + std::to_string(::getpid()));
    fs::create_directories(dir / "allow");
    const CurveKeyPair serverKey = generateCurveKeyPair(), viewerKey = generateCurveKeyPair();
    writeCurveCertificates(dir / "allow" / "viewer", viewerKey);
    base.curve = CurveServerOptions{serverKey, dir / "allow"};
    gClientCurve = CurveClientOptions{viewerKey, serverKey.publicKey};
  }
  base.publisher.encode.codec = Codec::Lz4;
  base.publisher.maxBatchBytes = 16 * 1024;

  std::printf("tilecast_bench_stream: %s, %dx%d, 5 levels (16-pixel tiles), ct-bone, LZ4, batches of 16 KiB / 2 ms, %s\n",
              scene.c_str(), size.width, size.height, curve ? "CURVE" : "no encryption");
  std::printf("machine: %s, %u hardware threads; load average before: %s; %d repetitions\n", bench::cpuModel().c_str(),
              std::thread::hardware_concurrency(), bench::loadAverage().c_str(), reps);

  const double renderMs = renderOnlyMs(volume, makeFrameRequest(base.initial, gScene), reps);
  std::printf("render only (engine, no network): %.1f ms per frame (median)\n\n", renderMs);

  const std::vector<Link> links = {{"loopback", 0}};
  const std::vector<int> viewerCounts = quick ? std::vector<int>{1, 4} : std::vector<int>{1, 4, 16};
  std::ofstream response(prefix + "-response.csv"), curves(prefix + "-curves.csv"), bytesCsv(prefix + "-bytes.csv");
  response << "link,bytes_per_s,mode,viewers,first_ms,p30_ms,complete_ms,complete_over_render,messages,bytes\n";
  curves << "link,mode,ms,fraction\n";
  std::printf("%-10s %-12s %7s %10s %10s %12s %9s %9s %10s\n", "link", "mode", "viewers", "first ms", "30% ms",
              "complete ms", "x render", "messages", "bytes");
  for (const Link& link : links) {
    for (bool overlap : {true, false}) {
      for (int viewers : viewerCounts) {
        const int caseReps = reps;
        ServerOptions o = base;
        o.publisher.holdUntilComplete = !overlap;
        std::vector<double> first, p30, complete;
        CaseResult last;
        for (int r = 0; r < caseReps; ++r) {
          last = runCase(o, viewers, 40.0 + 11 * r, 120000);
          for (const ViewerTimes& v : last.viewers) {
            first.push_back(v.firstMs);
            p30.push_back(v.p30Ms);
            complete.push_back(v.completeMs);
          }
        }
        const char* mode = overlap ? "overlapped" : "one-packet";
        const double c = median(complete);
        std::printf("%-10s %-12s %7d %10.1f %10.1f %12.1f %9.2f %9llu %10llu\n", link.name, mode, viewers,
                    median(first), median(p30), c, c / renderMs, (unsigned long long)last.messages,
                    (unsigned long long)last.bytes);
        response << link.name << ',' << link.bytesPerSecond << ',' << mode << ',' << viewers << ',' << median(first)
                 << ',' << median(p30) << ',' << c << ',' << c / renderMs << ',' << last.messages << ','
                 << last.bytes << '\n';
        if (viewers == 1)
          for (auto [ms, f] : last.viewers[0].curve) curves << link.name << ',' << mode << ',' << ms << ',' << f << '\n';
      }
    }
  }

  std::printf("\nbytes and messages per frame (loopback, one viewer), by codec and batch size:\n");
  std::printf("%-6s %12s %9s %10s %10s %12s\n", "codec", "batch bytes", "messages", "bytes", "raw bytes", "complete ms");
  bytesCsv << "codec,batch_bytes,messages,bytes,raw_bytes,ratio,complete_ms\n";
  for (Codec codec : {Codec::None, Codec::Lz4, Codec::Zstd})
    for (std::size_t batch : {std::size_t(0), std::size_t(16) << 10, std::size_t(64) << 10, std::size_t(256) << 10}) {
      ServerOptions o = base;
      o.publisher.encode.codec = codec;
      o.publisher.maxBatchBytes = batch;
      CaseResult r = runCase(o, 1, 33, 60000);
      std::printf("%-6s %12zu %9llu %10llu %10llu %12.1f\n", toString(codec), batch, (unsigned long long)r.messages,
                  (unsigned long long)r.bytes, (unsigned long long)r.rawBytes, r.viewers[0].completeMs);
      bytesCsv << toString(codec) << ',' << batch << ',' << r.messages << ',' << r.bytes << ',' << r.rawBytes << ','
               << (r.bytes ? double(r.rawBytes) / double(r.bytes) : 0) << ',' << r.viewers[0].completeMs << '\n';
    }
  std::printf("\nload average after: %s\n", bench::loadAverage().c_str());
  return 0;
}
