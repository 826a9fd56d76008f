// What the server tests share: a server on ephemeral loopback ports serving on its own thread,
// small frames, and the image `tilecast render` makes of the same request.
#pragma once

#include <memory>
#include <thread>
#include <vector>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"

namespace tilecast::test {

inline std::shared_ptr<const Volume> phantom48() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(48));
  return v;
}

// A server on loopback, serving on its own thread for the test's lifetime: on ephemeral ports, or
// on the endpoints given (a test that restarts a server on the same ports; an empty tile endpoint
// is the control port + 1, which another socket may hold).
class RunningServer {
 public:
  explicit RunningServer(transport::ServerOptions o, std::shared_ptr<const Volume> volume = phantom48(),
                         TransferFunction tf = {})
      : RunningServer(std::move(o), Scene::single(std::move(volume), std::move(tf))) {}
  RunningServer(transport::ServerOptions o, Scene scene, std::string endpoint = "tcp://127.0.0.1:*",
                std::string pubEndpoint = "") {
    o.controlEndpoint = std::move(endpoint);
    o.pubEndpoint = std::move(pubEndpoint);
    server = std::make_unique<transport::Server>(std::move(scene), o);
    thread = std::thread([this] { server->run(); });
  }
  ~RunningServer() {
    server->stop();
    thread.join();
  }
  std::string endpoint() const { return server->controlEndpoint(); }
  std::unique_ptr<transport::Server> server;
  std::thread thread;
};

inline transport::ServerOptions smallFrames(ImageSize size = {96, 80}) {
  transport::ServerOptions o;
  o.initial.size = size;
  o.initial.refinement = Refinement::fromLevels(4);
  o.threads = 2;
  return o;
}

// What `tilecast render` writes for a scene and settings at this orbit camera and the server's
// size: the one-shot image quantised to RGBA8.
inline std::vector<std::uint8_t> reference(const Scene& scene, const RenderSettings& settings,
                                           const transport::ServerOptions& o, double az, double el, double zoom) {
  Image img = render(scene, Camera::orbit(scene.primary().volume->grid(), az, el, zoom), settings, o.initial.size);
  TileLevel all;
  all.rgba = img.rgba;
  all.pixelCount = img.width * img.height;
  return transport::packPixels(all, transport::PixelFormat::Rgba8);
}

// The same for one volume with the server's settings (its default transfer function unless tf).
inline std::vector<std::uint8_t> reference(const std::shared_ptr<const Volume>& v, const transport::ServerOptions& o,
                                           double az, double el, double zoom, const TransferFunction* tf = nullptr) {
  return reference(Scene::single(v, tf ? *tf : defaultTransferFunction(*v)), o.initial.settings, o, az, el, zoom);
}

}  // namespace tilecast::test
