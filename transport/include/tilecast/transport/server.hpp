/// @file
/// The render server: one engine, a Publisher for tiles and a ROUTER for control (docs/PROTOCOL.md).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "tilecast/engine.hpp"
#include "tilecast/frame_parameters.hpp"
#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/publisher.hpp"

namespace tilecast::transport {

/// One finished (or superseded) frame, as the server reports it.
struct ServerFrameReport {
  std::uint64_t epoch = 0;
  int width = 0, height = 0;
  double renderMs = 0;        ///< the engine's time for the frame
  std::uint64_t bytes = 0;    ///< published for it (stream messages)
  std::uint64_t messages = 0;
  int viewers = 0;            ///< control connections open when it finished
  bool cancelled = false;     ///< a newer frame replaced it before it was complete
};

/// Where a Server listens, whom it admits, what it renders first, how it publishes.
struct ServerOptions {
  std::string controlEndpoint = "tcp://127.0.0.1:5555";
  std::string pubEndpoint;  ///< empty: the control port + 1 (or "*" when the control port is "*")
  /// The host viewers reach this machine by, put into the tile endpoint the welcome advertises.
  /// Needed when the tile endpoint binds a wildcard (0.0.0.0, *), which no viewer can connect to.
  std::string advertiseHost;
  /// CURVE encryption and ZAP authentication on both sockets; only clients whose public key is in
  /// the allow directory get in (reloadAllowList() re-reads it).
  std::optional<CurveServerOptions> curve;
  /// Allow a non-loopback endpoint without CURVE: anyone who reaches it can drive the server.
  bool insecure = false;
  PublisherOptions publisher;  ///< its endpoint and security are taken from the above
  std::size_t maxControlBytes = 64 * 1024;  ///< ZMQ_MAXMSGSIZE: a larger request drops the connection
  int threads = 0;
  /// The first frame; later ones follow the control messages (set_camera, set_params,
  /// set_transfer_function). Its transfer function is the scene's unless it chooses one.
  FrameParameters initial;
  /// Called on the serving thread for every frame, once complete or superseded. Keep it short.
  std::function<void(const ServerFrameReport&)> onFrame;
  /// Called on the serving thread with one-line notices (the allow list reloaded, ...).
  std::function<void(const std::string&)> onNotice;
};

/// What a Server has served so far.
struct ServerStats {
  std::uint64_t epoch = 0;
  std::uint64_t requests = 0, errors = 0, frames = 0;
  int viewers = 0;               ///< control connections open now
  std::uint64_t refused = 0;     ///< connections the allow list refused
  std::size_t allowedKeys = 0;
};

/// Thread-safe: run() serves on the calling thread until stop() is called from any thread. A
/// request never ends it: a bad one gets an error reply and the others are served on.
/// The constructor throws std::invalid_argument for options it refuses (a non-loopback endpoint
/// without CURVE or insecure, a wildcard tile endpoint without advertiseHost, a bad initial
/// frame, an unreadable allow directory) and std::runtime_error if an endpoint cannot be bound.
class Server {
 public:
  Server(Scene scene, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::string controlEndpoint() const;  ///< as bound
  std::string pubEndpoint() const;      ///< as advertised to viewers
  void run();
  void stop();  ///< async-signal-safe: an atomic store
  /// Re-reads the allow directory at the next poll (within ~20 ms). Async-signal-safe, for SIGHUP.
  void reloadAllowList();
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

/// True for endpoints only this machine can reach: tcp on 127.0.0.0/8, ::1 or localhost, ipc,
/// inproc.
bool isLoopbackEndpoint(const std::string& endpoint);
/// `bound` (tcp://HOST:PORT) with HOST replaced by `host`; `bound` itself when host is empty.
/// Throws std::invalid_argument if bound's host is a wildcard and no host is given.
std::string advertisedEndpoint(const std::string& bound, const std::string& host);

}  // namespace tilecast::transport
