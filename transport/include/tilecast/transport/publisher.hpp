/// @file
/// Publishes tile-levels as they are rendered: a TileSink whose deliver() only packs and queues
/// (the renderer never waits on the network); a sender thread batches, compresses and sends them on
/// a ZeroMQ PUB socket, and keeps the current frame so a viewer can ask for a snapshot.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tilecast/tile_sink.hpp"
#include "tilecast/transport/packet.hpp"

namespace tilecast::transport {

/// Where a Publisher binds and how it batches, compresses and paces.
struct PublisherOptions {
  std::string endpoint = "tcp://127.0.0.1:*";  ///< where the PUB socket binds
  EncodeOptions encode;
  /// A message is sent when it holds this many bytes, or its first record has waited
  /// maxBatchDelayMs (a frame's first message: its first pixels leave at once) or laterBatchDelayMs
  /// (the frame's other messages: each message costs every viewer a wake-up, so fewer and larger
  /// ones cost less per frame), or the frame is complete. maxBatchBytes = 0 sends every tile-level
  /// in its own message.
  std::size_t maxBatchBytes = 64 * 1024;
  double maxBatchDelayMs = 2.0;
  double laterBatchDelayMs = 8.0;
  int sendHighWaterMark = 1000;  ///< messages queued per subscriber before PUB drops
  /// The kernel's send buffer per subscriber connection (SO_SNDBUF, bytes); 0 keeps the OS's.
  /// Small values make a lagging subscriber's queue fill, and PUB drop, after little data.
  int sendBufferBytes = 0;
  /// The baseline without overlapped output: hold every tile-level until the frame is complete,
  /// then send the whole frame as one message.
  bool holdUntilComplete = false;
  /// Called on the sender thread after each message is published (fetch() may then have more).
  /// Keep it short and non-blocking: a Server uses it to wake its own loop.
  std::function<void()> onPublished;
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

  /// What one viewer has been sent of a frame through fetch(): per tile, how many of its levels
  /// (a fill counts as all of them). A default cursor has nothing.
  struct FetchCursor {
    std::uint64_t epoch = 0;
    std::vector<std::uint8_t> levels;  ///< per tile, in TileGrid order
    std::int64_t tileLevels = 0;       ///< their sum
  };
  /// One fetch's worth of tile-levels, as messages of type Fetched.
  struct Fetched {
    std::uint64_t epoch = 0;  ///< the frame they belong to: the newest announced
    std::vector<std::vector<std::uint8_t>> messages;
    std::size_t bytes = 0;    ///< of all messages
    bool complete = false;    ///< with these the cursor holds every tile-level of the frame
  };
  /// The per-viewer path (docs/PROTOCOL.md, "fetch"): the published tile-levels of the newest
  /// frame that the cursor lacks, coarse first (level 0 of every tile, then level 1 of every
  /// tile, ...), until `credit` bytes are reached (the last record may pass it: at least one
  /// record goes whenever one is lacking). The cursor moves past them; a cursor of an older
  /// frame starts over at the newest, so nothing of a superseded frame is ever sent. Called on
  /// any thread; the sender thread is not involved.
  Fetched fetch(FetchCursor& cursor, std::size_t credit);
  /// Moves the cursor past frame `epoch` if that is the newest (as if all of it had been sent),
  /// so that its fetches wait for the next frame; changes nothing if a newer one exists.
  void skip(FetchCursor& cursor, std::uint64_t epoch);
  /// Changes (increases) whenever fetch() may have something new: a message was published or a
  /// frame announced.
  std::uint64_t version() const;

  PublisherStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace tilecast::transport
