// Soak test of the render server (docs/RELIABILITY.md): one server and 16 viewers on loopback,
// for a number of frames (default 1000). Among the viewers: one reading at a tenth of the rate
// (a tiny receive queue and a slow hand), one that disconnects and reconnects every few seconds,
// one stalled for seconds and then continued, and three sending random camera changes. Every
// frame a viewer completes must equal the offline render of its camera bit for bit.
// Not a CTest test: it takes minutes and its figures are recorded by hand.
//   tilecast_soak [FRAMES] [SIZE]
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using Clock = std::chrono::steady_clock;

namespace {

std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  return h;
}

struct View {
  double az, el, zoom;
  bool operator<(const View& o) const { return std::tie(az, el, zoom) < std::tie(o.az, o.el, o.zoom); }
};

enum class Kind { Plain, Slow, Reconnecting, Stalled, Driver };
const char* name(Kind k) {
  switch (k) {
    case Kind::Plain: return "plain";
    case Kind::Slow: return "slow";
    case Kind::Reconnecting: return "reconnecting";
    case Kind::Stalled: return "stalled";
    case Kind::Driver: return "camera driver";
  }
  return "?";
}

struct Viewer {
  Kind kind = Kind::Plain;
  std::unique_ptr<Subscriber> sub;
  std::mutex mutex;
  std::map<std::uint64_t, std::uint64_t> completed;  // epoch -> hash of the completed frame
  std::uint64_t lastEpoch = 0;
  std::uint64_t snapshots = 0, gaps = 0, reconnects = 0;
  std::atomic<bool> stallNow{false};
};

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 1000;
  const int side = argc > 2 ? std::atoi(argv[2]) : 64;
  const auto volume = std::make_shared<const Volume>(makeSheppLogan(64));
  ServerOptions o;
  o.controlEndpoint = "tcp://127.0.0.1:*";
  o.initial.size = {side, side};
  o.initial.refinement = Refinement::fromLevels(4);
  o.threads = 2;
  Server server(Scene::single(volume), o);
  std::thread serving([&] { server.run(); });

  std::mutex viewsMutex;
  std::map<std::uint64_t, std::set<View>> views;  // epoch -> the cameras requested for it
  views[1].insert({o.initial.view.azimuthDeg, o.initial.view.elevationDeg, o.initial.view.zoom});

  auto connect = [&](Viewer& v) {
    SubscriberOptions so;
    so.controlEndpoint = server.controlEndpoint();
    so.clientName = name(v.kind);
    if (v.kind == Kind::Slow) so.receiveHighWaterMark = 2;
    v.sub = std::make_unique<Subscriber>(so);
    v.sub->onUpdate([&v](const ProgressiveImage& image) {
      if (v.kind == Kind::Slow) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (v.stallNow.exchange(false)) std::this_thread::sleep_for(std::chrono::seconds(3));
      if (!image.complete()) return;
      std::lock_guard lock(v.mutex);
      if (image.epoch() == v.lastEpoch) return;
      v.lastEpoch = image.epoch();
      v.completed[image.epoch()] = fnv1a(image.rgba8());
    });
  };
  std::vector<std::unique_ptr<Viewer>> viewers;
  for (int i = 0; i < 16; ++i) {
    auto v = std::make_unique<Viewer>();
    v->kind = i == 0 ? Kind::Slow : i == 1 ? Kind::Reconnecting : i == 2 ? Kind::Stalled : i < 6 ? Kind::Driver : Kind::Plain;
    connect(*v);
    viewers.push_back(std::move(v));
  }

  std::atomic<bool> done{false};
  const auto start = Clock::now();
  std::vector<std::thread> drivers;
  for (int d = 0; d < 3; ++d)
    drivers.emplace_back([&, d] {
      Viewer& v = *viewers[std::size_t(3 + d)];
      std::mt19937 rng(std::uint32_t(1000 + d));
      std::uniform_real_distribution<double> az(-180, 180), el(-60, 60), zoom(0.8, 2.0);
      std::uniform_int_distribution<int> pause(20, 160);
      while (!done.load()) {
        const View view{std::round(az(rng)), std::round(el(rng)), std::round(zoom(rng) * 10) / 10};
        const std::uint64_t epoch = v.sub->setCamera(view.az, view.el, view.zoom);
        {
          std::lock_guard lock(viewsMutex);
          views[epoch].insert(view);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(pause(rng)));
      }
    });
  std::thread chaos([&] {
    auto next = Clock::now();
    int tick = 0;
    while (!done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (Clock::now() < next) continue;
      next = Clock::now() + std::chrono::seconds(3);
      Viewer& r = *viewers[1];
      {
        const SubscriberStats st = r.sub->stats();
        std::lock_guard lock(r.mutex);
        r.snapshots += st.snapshots;
        r.gaps += st.gaps;
      }
      r.sub.reset();  // disconnect ...
      connect(r);     // ... and come back
      ++r.reconnects;
      if (++tick % 3 == 0) viewers[2]->stallNow.store(true);  // 3 s stopped every 9 s
    }
  });

  // Until the server has made the frames asked for; a minute without a new frame is a hang.
  std::uint64_t lastFrames = 0;
  auto lastProgress = Clock::now();
  bool hung = false;
  while (server.stats().frames < std::uint64_t(frames)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::uint64_t f = server.stats().frames;
    if (f != lastFrames) lastFrames = f, lastProgress = Clock::now();
    if (Clock::now() - lastProgress > std::chrono::seconds(60)) {
      hung = true;
      break;
    }
  }
  done.store(true);
  for (auto& t : drivers) t.join();
  chaos.join();
  // Every viewer but the stalled one must reach the last frame.
  const std::uint64_t last = server.stats().epoch;
  int behind = 0;
  for (auto& v : viewers)
    if (!v->sub->waitForComplete(last, 30000)) ++behind;
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

  // Offline renders of every camera of every epoch a viewer completed.
  std::map<std::uint64_t, std::set<std::uint64_t>> expected;  // epoch -> hashes of its candidate cameras
  auto expectedFor = [&](std::uint64_t epoch) -> const std::set<std::uint64_t>& {
    auto it = expected.find(epoch);
    if (it != expected.end()) return it->second;
    std::set<std::uint64_t>& hashes = expected[epoch];
    std::set<View> candidates;
    {
      std::lock_guard lock(viewsMutex);
      candidates = views[epoch];
    }
    for (const View& view : candidates) {
      FrameParameters p = o.initial;
      p.view.azimuthDeg = view.az;
      p.view.elevationDeg = view.el;
      p.view.zoom = view.zoom;
      const FrameRequest r = makeFrameRequest(p, Scene::single(volume));
      const Image img = render(r.scene, r.camera, r.settings, r.size);
      TileLevel all;
      all.rgba = img.rgba;
      all.pixelCount = img.width * img.height;
      hashes.insert(fnv1a(packPixels(all, PixelFormat::Rgba8)));
    }
    return hashes;
  };
  std::uint64_t checked = 0, mismatches = 0;
  std::printf("%-14s %9s %9s %9s %9s %10s\n", "viewer", "completed", "mismatch", "snapshots", "gaps", "reconnects");
  for (auto& v : viewers) {
    std::uint64_t bad = 0;
    std::lock_guard lock(v->mutex);
    for (const auto& [epoch, hash] : v->completed) {
      ++checked;
      if (!expectedFor(epoch).count(hash)) ++bad;
    }
    mismatches += bad;
    const SubscriberStats st = v->sub->stats();
    std::printf("%-14s %9zu %9llu %9llu %9llu %10llu\n", name(v->kind), v->completed.size(), (unsigned long long)bad,
                (unsigned long long)(v->snapshots + st.snapshots), (unsigned long long)(v->gaps + st.gaps),
                (unsigned long long)v->reconnects);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const ServerStats ss = server.stats();
  std::printf("frames %llu in %.1f s (%dx%d, 4 levels), requests %llu, errors %llu; %llu completed frames checked, "
              "%llu differ from the offline render; %d viewers short of the last frame; peak RSS %.1f MiB%s\n",
              (unsigned long long)ss.frames, seconds, side, side, (unsigned long long)ss.requests,
              (unsigned long long)ss.errors, (unsigned long long)checked, (unsigned long long)mismatches, behind,
              double(usage.ru_maxrss) / 1024, hung ? "; HUNG: no new frame for 60 s" : "");
  viewers.clear();
  server.stop();
  serving.join();
  return hung || mismatches || behind ? 1 : 0;
}
