// The viewer's link to a server over loopback: the volume description on connecting, camera
// requests answered and coalesced, the frame assembled on the caller's thread, and reconnection
// when the server goes away and comes back.
#include <catch2/catch.hpp>

#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "model/frame_view.hpp"
#include "model/orbit_view.hpp"
#include "net/server_link.hpp"
#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "../transport/loopback_server.hpp"

using namespace tilecast;
using namespace tilecast::viewer;

namespace {

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(40));
  return v;
}

// Small frames of the phantom, on ephemeral ports or on the endpoints given.
class RunningServer : public test::RunningServer {
 public:
  explicit RunningServer(const std::string& endpoint = "tcp://127.0.0.1:*", const std::string& pubEndpoint = "")
      : test::RunningServer(options(), Scene::single(phantom()), endpoint, pubEndpoint) {}

 private:
  static transport::ServerOptions options() {
    transport::ServerOptions o;
    o.initial.size = {48, 40};
    o.initial.refinement = Refinement::fromLevels(3);
    o.threads = 2;
    return o;
  }
};

// The caller's side, as the UI thread does it: events applied to a FrameView, waiting on the
// link's wake-up with a bounded timeout.
struct Viewer {
  std::mutex mutex;
  std::condition_variable woken;
  bool pending = false;
  ServerLink link;
  FrameView frame;
  std::uint64_t generation = 0, connections = 0, newestReply = 0, disconnects = 0;
  std::optional<VolumeInfo> volume;

  explicit Viewer(const std::string& endpoint, double retryMs = 1000)
      : link([&] {
          LinkOptions o;
          o.endpoint = endpoint;
          o.retryMs = retryMs;
          o.pingMs = 200;
          o.connectTimeoutMs = 500;
          o.requestTimeoutMs = 1000;
          o.wake = [this] {
            std::lock_guard lock(mutex);
            pending = true;
            woken.notify_all();
          };
          return o;
        }()) {}

  void apply() {
    for (LinkEvent& e : link.poll()) {
      if (e.generation != generation) {
        generation = e.generation;
        frame.reset();
      }
      if (e.kind == LinkEvent::Kind::Connected) ++connections, volume = e.volume;
      if (e.kind == LinkEvent::Kind::Message) frame.apply(e.message, e.fromSnapshot);
      if (e.kind == LinkEvent::Kind::Reply) newestReply = std::max(newestReply, e.epoch);
      if (e.kind == LinkEvent::Kind::Disconnected) ++disconnects;
    }
  }

  template <class Pred> bool waitFor(Pred done, double timeoutMs) {
    const auto deadline = Clock::now() + std::chrono::duration<double, std::milli>(timeoutMs);
    for (;;) {
      apply();
      if (done()) return true;
      std::unique_lock lock(mutex);
      if (!woken.wait_until(lock, deadline, [&] { return pending; })) return false;
      pending = false;
    }
  }
};

std::vector<std::uint8_t> reference(double az, double el, double zoom) {
  const Image img = render(Scene::single(phantom(), defaultTransferFunction(*phantom())),
                           Camera::orbit(phantom()->grid(), az, el, zoom), {}, {48, 40});
  TileLevel all;
  all.rgba = img.rgba;
  all.pixelCount = img.width * img.height;
  return transport::packPixels(all, transport::PixelFormat::Rgba8);
}

}  // namespace

TEST_CASE("the link describes the volume, sends the camera and hands every record over", "[viewer][link]") {
  RunningServer rs;
  Viewer v(rs.endpoint());
  REQUIRE(v.waitFor([&] { return v.connections == 1 && v.frame.complete(); }, 20000));
  REQUIRE(v.volume);
  CHECK(v.volume->grid.dims[0] == 40);
  CHECK(v.volume->range.hi == phantom()->range().hi);
  CHECK(v.volume->tf.name == defaultTransferFunction(*phantom()).name);
  // The server's quality target, with the early termination left to it (null on the wire).
  CHECK(v.volume->settings.qualityDb == RenderSettings{}.qualityDb);
  CHECK(std::isnan(v.volume->settings.ertAlpha));
  REQUIRE(v.volume->fields.size() == 1);  // the scene's one field: no dose for the dose bar
  CHECK(v.volume->fields[0].kind == "scalar");
  CHECK_FALSE(v.volume->hasDose());
  v.link.sendCamera(cameraRequests(&v.volume->grid, OrbitView{40, 10, 1.1}, nullptr), Clock::now());
  REQUIRE(v.waitFor([&] { return v.newestReply > 0 && v.frame.epoch() >= v.newestReply && v.frame.complete(); }, 20000));
  CHECK(v.frame.image().rgba8() == reference(40, 10, 1.1));
  CHECK(v.link.connected());
  CHECK_FALSE(v.link.busy());
}

TEST_CASE("a burst of cameras is coalesced by the link: the newest is shown", "[viewer][link]") {
  RunningServer rs;
  Viewer v(rs.endpoint());
  REQUIRE(v.waitFor([&] { return v.connections == 1; }, 20000));
  for (int i = 0; i <= 30; ++i) v.link.sendCamera(cameraRequests(nullptr, OrbitView{i * 2.0, 0, 1.2}, nullptr), Clock::now());
  REQUIRE(v.waitFor([&] { return !v.link.busy() && v.newestReply > 0 && v.frame.epoch() >= v.newestReply && v.frame.complete(); },
                    20000));
  CHECK(v.frame.image().rgba8() == reference(60, 0, 1.2));
  CHECK(rs.server->stats().requests < 31);  // some cameras never left the viewer
}

TEST_CASE("an unreachable server is reported, and the link keeps trying", "[viewer][link]") {
  Viewer v("tcp://127.0.0.1:1", 100);  // port 1: nobody listens
  REQUIRE(v.waitFor([&] { return v.link.status().find("cannot reach") != std::string::npos; }, 10000));
  CHECK_FALSE(v.link.connected());
  CHECK_THAT(v.link.status(), Catch::Contains("tcp://127.0.0.1:1") && Catch::Contains("retrying"));
}

TEST_CASE("a restarted server is noticed and followed from its first frame", "[viewer][link][reconnect]") {
  auto first = std::make_unique<RunningServer>();
  const std::string endpoint = first->endpoint(), tiles = first->server->pubEndpoint();
  Viewer v(endpoint, 100);
  REQUIRE(v.waitFor([&] { return v.connections == 1 && v.frame.complete(); }, 20000));
  // Drive the epoch up, so the new server's frames are older than what the viewer has seen.
  for (int i = 0; i < 5; ++i) {
    v.link.sendCamera(cameraRequests(nullptr, OrbitView{double(i), 0, 1.3}, nullptr), Clock::now());
    REQUIRE(v.waitFor([&] { return !v.link.busy(); }, 10000));
  }
  REQUIRE(v.waitFor([&] { return v.frame.epoch() >= v.newestReply && v.frame.complete(); }, 20000));
  const std::uint64_t before = v.frame.epoch();
  REQUIRE(before > 2);
  first.reset();
  REQUIRE(v.waitFor([&] { return !v.link.connected(); }, 10000));
  RunningServer second(endpoint, tiles);  // the same ports, which the first has just freed
  REQUIRE(v.waitFor([&] { return v.connections == 2 && v.link.connected() && v.frame.complete(); }, 20000));
  CHECK(v.frame.epoch() < before);
  CHECK(v.disconnects >= 1);
  CHECK(v.frame.image().rgba8() == reference(0, 0, 1.3));
}
