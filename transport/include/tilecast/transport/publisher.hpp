/// @file
/// Publishes tile-levels as they are rendered: a TileSink whose deliver() only packs and queues
/// (the renderer never waits on the network); a sender thread batches, compresses and sends them on
/// a ZeroMQ PUB socket, and keeps the current frame so a viewer can ask for a snapshot.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tilecast/tile_sink.hpp"
#include "tilecast/transport/packet.hpp"

namespace tilecast::transport {

/// Emulates a slow link in the sender, for benchmarks: a token bucket of bytesPerSecond (0: off)
/// and a fixed delay before each message leaves.
struct LinkEmulation {
  double bytesPerSecond = 0;
  double latencyMs = 0;
};

/// Where a Publisher binds and how it batches, compresses and paces.
struct PublisherOptions {
  std::string endpoint = "tcp://127.0.0.1:*";  ///< where the PUB socket binds
  EncodeOptions encode;
  /// A message is sent when it holds this many bytes, or its first record has waited this long,
  /// or the frame is complete. maxBatchBytes = 0 sends every tile-level in its own message.
  std::size_t maxBatchBytes = 64 * 1024;
  double maxBatchDelayMs = 2.0;
  int sendHighWaterMark = 1000;  ///< messages queued per subscriber before PUB drops
  /// The kernel's send buffer per subscriber connection (SO_SNDBUF, bytes); 0 keeps the OS's.
  /// Small values make a lagging subscriber's queue fill, and PUB drop, after little data.
  int sendBufferBytes = 0;
  LinkEmulation link;
  /// The baseline without overlapped output: hold every tile-level until the frame is complete,
  /// then send the whole frame as one message.
  bool holdUntilComplete = false;
  /// CURVE: the server's secret key (Z85) and the ZAP domain whose allow list admits subscribers.
  /// Empty: no encryption (a Server sets these from its own options).
  std::string curveSecretKey;
  std::string zapDomain;
};

/// What a Publisher has sent so far.
struct PublisherStats {
  std::uint64_t messages = 0, records = 0;
  std::uint64_t bytes = 0;     ///< as sent
  std::uint64_t rawBytes = 0;  ///< the pixels the records stand for, before compression (rawSize)
  std::uint64_t droppedStale = 0;  ///< queued tile-levels of superseded frames never sent
  std::uint64_t completeEpoch = 0;  ///< the newest frame whose every tile-level has been sent
};

/// Thread-safe. Throws std::runtime_error if the endpoint cannot be bound.
class Publisher : public TileSink {
 public:
  explicit Publisher(PublisherOptions options = {});
  ~Publisher() override;
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  std::string endpoint() const;  ///< as bound (the port chosen for "*")

  /// Announces the frame that the next deliveries belong to. Tile-levels of older frames still
  /// queued are dropped; the snapshot store restarts.
  void beginFrame(std::uint64_t epoch, int width, int height, Refinement refinement);
  void deliver(const TileLevel& tileLevel) override;

  /// The current frame as snapshot messages (type 2, the last one flagged), taken after every
  /// tile-level queued so far was published; their sequence is that of the last published message.
  struct Snapshot {
    std::uint64_t epoch = 0, sequence = 0;
    std::vector<std::vector<std::uint8_t>> messages;
  };
  Snapshot snapshot();

  PublisherStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace tilecast::transport
