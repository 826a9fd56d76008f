/// @file
/// A viewer's side of the protocol: follows a server's frames into a ProgressiveImage, repairing
/// gaps with snapshots (docs/PROTOCOL.md, "Following a frame").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/packet.hpp"
#include "tilecast/transport/progressive_image.hpp"

namespace tilecast::transport {

/// How a viewer receives tiles (docs/PROTOCOL.md, "Two ways to follow frames").
enum class Delivery {
  Stream,  ///< the PUB stream: every tile-level as it is published, to every subscriber at once
  Fetch,   ///< the per-viewer path: fetch requests, paced by this viewer's link, coarse first
  Auto,    ///< the stream if a probe at connection finds the link fast, else fetch; from fetch to
           ///< the stream after a frame fetched fast, back to fetch when the stream drops messages
};
/// "stream", "fetch", "auto"; throws std::invalid_argument for other names.
Delivery parseDelivery(const std::string& name);
const char* toString(Delivery delivery);

/// Which server a Subscriber follows and how patiently.
struct SubscriberOptions {
  std::string controlEndpoint;       ///< the server's ROUTER, e.g. tcp://127.0.0.1:5555
  std::string clientName = "tilecast";
  int receiveHighWaterMark = 1000;   ///< messages; tiny values force drops (for tests)
  int receiveBufferBytes = 0;        ///< the kernel's receive buffer (SO_RCVBUF, bytes); 0 keeps the OS's
  double connectTimeoutMs = 5000;
  /// With an incomplete frame and no tile message for this long (at least; on a slow link, as
  /// long as two of the largest messages take at the measured rate), ask for a snapshot: a message
  /// lost before the subscription took effect (or the frame's last one) would otherwise stay lost.
  double idleRepairMs = 150;
  /// Ask for a snapshot of the server's current frame as soon as connected (a late joiner's
  /// picture). False for a viewer that changes the camera at once: the old frame's snapshot would
  /// travel on the control connection ahead of the camera's reply, on a slow link for seconds.
  bool snapshotOnJoin = true;
  /// Stream messages held while a snapshot is on its way, at most (by count and by decoded
  /// bytes); beyond, they are all dropped and a new snapshot is asked for once this one is in.
  std::size_t maxBufferedMessages = 256;
  std::size_t maxBufferedBytes = 64u << 20;
  /// Snapshot requests that did not repair the frame are spaced out from this, doubling up to
  /// the maximum, so a server whose snapshots keep failing is not asked again at once.
  double snapshotBackoffMinMs = 25, snapshotBackoffMaxMs = 2000;
  Delivery delivery = Delivery::Stream;
  /// Fetch: the fetches out carry about twice this of the link as measured, which is what any
  /// control reply waits behind: two replies of this each (credit = rate × this, within
  /// [fetchMinCredit, fetchMaxCredit], at most twice the last), or, on a slow link nearby (a
  /// fetch's ~400 bytes of overhead are ≥ 2 % of a reply, and the probe's round trip carries less
  /// than that), one of twice this, which halves the fetches and their overhead. The fetch that
  /// waits for a new frame asks for fetchMinCredit, so that frame's first tiles leave at once.
  double fetchTargetMs = 100;
  std::size_t fetchMinCredit = 4096, fetchMaxCredit = 4u << 20;
  /// Auto: a link measured at this many bytes per second or faster (by the probe, or while a
  /// frame was fetched) is served by the stream.
  double streamAboveBytesPerSecond = 8e6;
  /// Auto: start on the stream only if the probe's round trip is at most this long (a viewer far
  /// away fetches its first frame, then streams if that came fast).
  double streamWithinRoundTripMs = 5;
  /// Time probe requests at connection (an empty one for the round trip, 8 KB, and 64 KB if that
  /// came at 1 MB/s or faster): Auto chooses its first path by the rate, the first fetch credit
  /// and the stream's first timeouts follow it. False: no probe (Auto starts on fetch).
  bool probeLink = true;
  DecodeLimits limits;
  /// Called on the network thread with every decoded message in the order it is applied
  /// (snapshot parts with fromSnapshot set, wireBytes as received), before onUpdate's callback:
  /// a viewer whose model lives on another thread takes the records from here instead of copying
  /// images. Given here, not later, so that not even the first message is missed. Keep it short.
  std::function<void(const Message& message, bool fromSnapshot, std::size_t wireBytes)> onMessage;
  /// CURVE: this client's key pair and the server's public key. Without it, plain TCP.
  std::optional<CurveClientOptions> curve;
};

/// Per frame, times from the moment the frame was asked for (the set_* request that started it,
/// or the welcome for the first frame seen) to when the viewer had the pixels.
struct SubscriberFrameStats {
  std::uint64_t epoch = 0;
  double firstPixelMs = -1, pixels30Ms = -1, completeMs = -1;
  /// The same moments on the system clock (ms since 1970), to compare viewers on one machine:
  /// when the frame was asked for (-1: by another viewer) and when it was complete.
  double requestedUnixMs = -1, completeUnixMs = -1;
  std::uint64_t messages = 0, bytes = 0, rawBytes = 0;
  double compressionRatio() const { return bytes ? double(rawBytes) / double(bytes) : 0; }
};

/// What a Subscriber has received so far.
struct SubscriberStats {
  SubscriberFrameStats frame;  ///< the current frame
  std::uint64_t messages = 0, bytes = 0;
  std::uint64_t gaps = 0, snapshots = 0, malformed = 0, staleDropped = 0;
  std::uint64_t bufferOverflows = 0;   ///< times the buffer held for a snapshot was full and dropped
  std::size_t maxBufferedBytes = 0;    ///< the most it held (decoded bytes)
  bool fetching = false;               ///< on the per-viewer path now (Delivery::Fetch, or Auto)
  std::uint64_t fetches = 0, fetchRestarts = 0, switches = 0;  ///< switches: Auto's changes of path
  double linkBytesPerSecond = 0;       ///< as fetch replies measured it; 0: not measured
  double roundTripMs = 0;              ///< the probe's at connection (an empty request); 0: no probe
  int fetchesAtOnce = 0;               ///< fetches kept out while replies come back full (1 or 2)
};

/// Runs a network thread that owns the SUB and DEALER sockets. The public calls are thread-safe.
class Subscriber {
 public:
  /// Connects and says hello; throws std::runtime_error if the server does not answer in time (the
  /// message says what may be wrong: no server, or one that wants a CURVE key) or speaks another
  /// protocol version, std::invalid_argument for an endpoint that is not tcp://HOST:PORT (or ipc://).
  ///
  /// Trusts nothing the server sends: a tile message that does not fit the frame it belongs to is
  /// rejected (counted in malformed) and repaired by a snapshot; frames are capped by
  /// options.limits; the network thread turns to the control socket after a bounded number of
  /// stream messages, however fast they come.
  explicit Subscriber(SubscriberOptions options);
  ~Subscriber();
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  /// Sends a control request (a JSON object) and returns the reply's JSON text. Throws
  /// std::runtime_error on timeout. While it waits, `waiting` (if given) is called about once a
  /// second with the milliseconds waited so far, so a caller can say why it is still waiting.
  std::string request(const std::string& json, double timeoutMs = 5000,
                      const std::function<void(double waitedMs)>& waiting = {});
  /// set_camera with an orbit; returns the epoch of the frame that will show it.
  std::uint64_t setCamera(double azimuthDeg, double elevationDeg, double zoom);

  /// Waits until the frame of an epoch ≥ minEpoch is complete.
  bool waitForComplete(std::uint64_t minEpoch, double timeoutMs) const;
  ProgressiveImage image() const;
  SubscriberStats stats() const;
  std::string welcome() const;  ///< the server's welcome, as JSON text

  /// Called on the network thread after every applied message; keep it short, and do not call
  /// onUpdate() from inside it. Once onUpdate() returns, the previous callback is not running and
  /// will not be called again. May be called at once.
  void onUpdate(std::function<void(const ProgressiveImage&)> callback);

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace tilecast::transport
