/// @file
/// The render server: one engine, a Publisher for tiles and a ROUTER for control (docs/PROTOCOL.md).
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "tilecast/engine.hpp"
#include "tilecast/transport/publisher.hpp"

namespace tilecast::transport {

/// Where a Server listens, what it renders first, how it publishes.
struct ServerOptions {
  std::string controlEndpoint = "tcp://127.0.0.1:5555";
  std::string pubEndpoint;  ///< empty: the control port + 1 (or "*" when the control port is "*")
  PublisherOptions publisher;  ///< its endpoint is taken from pubEndpoint
  std::size_t maxControlBytes = 64 * 1024;  ///< ZMQ_MAXMSGSIZE: a larger request drops the connection
  int threads = 0;
  /// The first frame (its scene: the server's, if left empty); later ones follow the control
  /// messages.
  FrameRequest initial;
  double azimuthDeg = 0, elevationDeg = 0, zoom = 1.3;
};

/// What a Server has served so far.
struct ServerStats {
  std::uint64_t epoch = 0;
  std::uint64_t requests = 0, errors = 0, frames = 0;
};

/// Thread-safe: run() serves on the calling thread until stop() is called from any thread.
/// Throws std::runtime_error from the constructor if an endpoint cannot be bound.
class Server {
 public:
  Server(Scene scene, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::string controlEndpoint() const;  ///< as bound
  std::string pubEndpoint() const;
  void run();
  void stop();
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace tilecast::transport
