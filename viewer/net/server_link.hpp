// The viewer's network side. A link thread owns the connection to one server: it connects (and
// reconnects when the server goes away or restarts), sends the UI's requests, coalescing those
// that a newer one makes moot, and hands everything that arrives to the UI thread as events.
// The Subscriber's network thread decodes the tile stream; its messages are handed over as they
// are, and the UI thread applies them to its own model. Nothing here touches GUI state.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/volume_info.hpp"
#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/packet.hpp"
#include "tilecast/transport/subscriber.hpp"

namespace tilecast::viewer {

using Clock = std::chrono::steady_clock;

/// Something the UI thread learns from the link, in the order it happened.
struct LinkEvent {
  enum class Kind {
    Connected,     ///< welcome (JSON text) and, if the server answered it, volume
    Disconnected,  ///< text: why, and that it keeps trying
    Message,       ///< a decoded tile message
    Reply,         ///< a set_* request was accepted: the frame `epoch` shows it (eventTime: its UI event)
    Error,         ///< text: the server refused a request, or a reply made no sense
    FrameStats,    ///< the reply to a frame_stats request (`reply`; an error from an older server)
  };
  Kind kind = Kind::Message;
  std::uint64_t generation = 0;  ///< +1 per connection: a new one starts the picture afresh
  std::string text;
  std::optional<VolumeInfo> volume;
  nlohmann::json reply;  ///< FrameStats: the server's reply as it came
  transport::Message message;
  bool fromSnapshot = false;
  std::size_t wireBytes = 0;
  std::uint64_t epoch = 0;
  Clock::time_point eventTime{};
  /// Reply and Error: the ticket of the queued item whose last request this answered (0 for the
  /// earlier requests of an item of several).
  std::uint64_t ticket = 0;
};

/// Where the link connects and how patiently.
struct LinkOptions {
  std::string endpoint;
  std::string clientName = "tilecast view";
  int receiveHighWaterMark = 1000;
  transport::Delivery delivery = transport::Delivery::Auto;
  double connectTimeoutMs = 1500;
  double retryMs = 1000;   ///< between attempts while the server cannot be reached
  double pingMs = 1000;    ///< an idle link says hello this often, to notice a lost or restarted server
  double requestTimeoutMs = 3000;
  std::optional<transport::CurveClientOptions> curve;  ///< CURVE; without it, plain TCP
  std::function<void()> wake;  ///< called (on the link's threads) after events were queued
};

/// Starts its thread at once and never throws for an unreachable server: it reports it as a
/// Disconnected event and retries. The public calls are thread-safe; poll() belongs to one thread.
class ServerLink {
 public:
  explicit ServerLink(LinkOptions options);
  ~ServerLink();
  ServerLink(const ServerLink&) = delete;
  ServerLink& operator=(const ServerLink&) = delete;

  /// The set_camera requests for one camera (see cameraRequests): a newer camera replaces one
  /// still waiting to be sent, so the server sees the camera at interaction rate, never a backlog.
  /// Returns a ticket: once a Reply or Error event carries it (or a later ticket), this request,
  /// or the newer one that replaced it, has been answered.
  std::uint64_t sendCamera(std::vector<nlohmann::json> requests, Clock::time_point eventTime);
  /// Any other request. A waiting set_params absorbs a newer one's fields; a waiting
  /// set_transfer_function is replaced by a newer one; others are sent in order.
  std::uint64_t send(nlohmann::json request, Clock::time_point eventTime);
  /// Everything that arrived since the last call.
  std::vector<LinkEvent> poll();
  /// One line for the window: connected, or why not.
  std::string status() const;
  bool connected() const;
  /// Requests queued or in flight.
  bool busy() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace tilecast::viewer
