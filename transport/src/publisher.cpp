#include "tilecast/transport/publisher.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <thread>
#include <variant>

#include <zmq.hpp>

#include "zmq_context.hpp"

namespace tilecast::transport {

namespace {

using Clock = std::chrono::steady_clock;

struct QueuedTile {
  std::uint64_t epoch;
  std::uint16_t tileX, tileY;
  std::uint8_t level;
  bool fill;                 // the whole tile is pixels' one pixel
  std::uint32_t pixelCount;  // a fill: the tile's width × height
  std::vector<std::uint8_t> pixels;  // packed
};

void addRecord(MessageBuilder& builder, const QueuedTile& t) {
  if (t.fill) builder.addFill(t.tileX, t.tileY, t.pixelCount, t.pixels);
  else builder.add(t.tileX, t.tileY, t.level, t.pixelCount, t.pixels);
}

struct FrameInfo {
  std::uint64_t epoch = 0;
  int width = 0, height = 0;
  Refinement refinement;
  std::int64_t tileLevels = 0;  // in the whole frame; a fill stands for all of its tile's
  TileGrid tiles() const { return {width, height, refinement.tileSize}; }
  // The header of a message of this frame.
  MessageHeader header(MessageType type, std::uint64_t sequence) const {
    MessageHeader h;
    h.type = type;
    h.epoch = epoch;
    h.sequence = sequence;
    h.width = std::uint16_t(width);
    h.height = std::uint16_t(height);
    h.refinement = refinement;
    return h;
  }
};

struct SnapshotRequest {
  std::promise<Publisher::Snapshot> reply;
};

}  // namespace

struct Publisher::Impl {
  PublisherOptions options;
  zmq::socket_t socket;
  std::string endpoint;

  std::mutex mutex;
  std::condition_variable wake;
  std::deque<QueuedTile> queue;
  std::size_t queuedBytes = 0;           // of the pixels in queue
  std::int64_t queuedTileLevels = 0;     // of the newest frame, queued since beginFrame (a fill: all its tile's)
  bool senderIdle = false;               // the sender waits with no message open: wake it for any tile
  std::deque<std::shared_ptr<SnapshotRequest>> snapshotRequests;
  FrameInfo frame;  // the newest announced frame (guarded by mutex)
  bool stop = false;
  PublisherStats stats;  // guarded by mutex

  // Sender-thread state. `sending` and `store` change on the sender thread only, under
  // storeMutex, so that fetch() may read them on any thread.
  mutable std::mutex storeMutex;
  std::atomic<std::uint64_t> version{0};  // +1 per publication and frame announced
  FrameInfo sending;
  std::int64_t sentTileLevels = 0;  // a fill counts as all of its tile's levels
  std::uint64_t sequence = 0;
  // Per tile of the frame being sent, its packed levels so far (the snapshot store).
  std::vector<std::vector<QueuedTile>> store;
  std::vector<QueuedTile> unpublished;  // in the message being built
  MessageBuilder builder;
  Clock::time_point batchStart;
  bool firstOfFrame = true;  // the open message is its frame's first
  std::thread thread;

  explicit Impl(PublisherOptions o)
      : options(std::move(o)), socket(zmqContext(), zmq::socket_type::pub), builder(options.encode) {
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::sndhwm, options.sendHighWaterMark);
    if (options.sendBufferBytes > 0) socket.set(zmq::sockopt::sndbuf, options.sendBufferBytes);
    if (!options.curveSecretKey.empty()) {
      socket.set(zmq::sockopt::curve_server, true);
      socket.set(zmq::sockopt::curve_secretkey, options.curveSecretKey);
      socket.set(zmq::sockopt::zap_domain, options.zapDomain);
    }
    try {
      socket.bind(options.endpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error("publisher: cannot bind " + options.endpoint + ": " + e.what());
    }
    endpoint = socket.get(zmq::sockopt::last_endpoint);
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    wake.notify_all();
    thread.join();
  }

  void startMessage() {
    builder.begin(sending.header(MessageType::Tiles, sequence + 1));
    batchStart = Clock::now();
    firstOfFrame = sentTileLevels == 0;
  }

  // When the open message must go: soon for a frame's first, later for the others.
  Clock::time_point batchDeadline() const {
    const double ms = firstOfFrame ? options.maxBatchDelayMs : options.laterBatchDelayMs;
    return batchStart + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(ms));
  }

  void flush() {
    if (builder.records() == 0) return;
    const bool complete = sentTileLevels == sending.tileLevels;
    const std::size_t raw = builder.rawPixelBytes();
    const std::uint32_t records = builder.records();
    std::vector<std::uint8_t> bytes = builder.finish(complete ? kFlagFrameComplete : 0);
    // The snapshot store holds exactly what has been published, up to `sequence`. It takes the
    // message's records before the message goes out, so that a fetch made after a viewer has seen
    // the message on the stream finds them (snapshots are served on this thread, between messages).
    const TileGrid tiles = sending.tiles();
    {
      std::lock_guard lock(storeMutex);
      for (QueuedTile& t : unpublished) store[std::size_t(tiles.indexOf(t.tileX, t.tileY))].push_back(std::move(t));
    }
    unpublished.clear();
    // PUB never blocks: at the high-water mark it drops for that subscriber, who sees the gap.
    socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    ++sequence;
    ++version;
    if (options.onPublished) options.onPublished();
    std::lock_guard lock(mutex);
    ++stats.messages;
    stats.records += records;
    stats.bytes += bytes.size();
    stats.rawBytes += raw;
    if (complete) stats.completeEpoch = sending.epoch;
  }

  void add(QueuedTile&& t) {
    if (builder.records() == 0) startMessage();
    addRecord(builder, t);
    sentTileLevels += t.fill ? sending.refinement.levels : 1;
    unpublished.push_back(std::move(t));
    const bool frameDone = sentTileLevels == sending.tileLevels;
    if (frameDone || (!options.holdUntilComplete && builder.bytes() >= options.maxBatchBytes)) flush();
  }

  Publisher::Snapshot makeSnapshot(const FrameInfo& newest) {
    Publisher::Snapshot s;
    s.epoch = sending.epoch;
    s.sequence = sequence;
    if (newest.epoch != sending.epoch) {
      // A newer frame was announced but none of it sent yet: it is empty so far.
      s.epoch = newest.epoch;
      return s;
    }
    if (sending.width == 0) return s;
    MessageBuilder b(options.encode);
    auto start = [&] { b.begin(sending.header(MessageType::Snapshot, sequence)); };
    start();
    for (const auto& tile : store)
      for (const QueuedTile& t : tile) {
        addRecord(b, t);
        if (b.bytes() >= 256 * 1024) {
          s.messages.push_back(b.finish());
          start();
        }
      }
    s.messages.push_back(b.finish(kFlagSnapshotEnd));
    return s;
  }

  void run() {
    for (;;) {
      std::deque<QueuedTile> batch;
      std::deque<std::shared_ptr<SnapshotRequest>> requests;
      FrameInfo newest;
      {
        std::unique_lock lock(mutex);
        const auto deadline = batchDeadline();
        // With a message open, wait for its deadline, for enough bytes to fill it, or for the
        // frame's last tile-level: not for every tile-level (a wake per tile-level would take
        // the render threads' cores thousands of times a frame).
        auto due = [&] {
          return stop || !snapshotRequests.empty() || builder.bytes() + queuedBytes >= options.maxBatchBytes ||
                 (queuedTileLevels == frame.tileLevels && !queue.empty());
        };
        auto ready = [&] { return stop || !queue.empty() || !snapshotRequests.empty(); };
        if (builder.records() > 0 && !options.holdUntilComplete) {
          wake.wait_until(lock, deadline, due);
        } else {
          senderIdle = true;
          wake.wait(lock, ready);
          senderIdle = false;
        }
        if (stop) return;
        batch.swap(queue);
        queuedBytes = 0;
        requests.swap(snapshotRequests);
        newest = frame;
      }
      for (QueuedTile& t : batch) {
        if (t.epoch != sending.epoch) {
          if (t.epoch != newest.epoch) {  // of a frame superseded since it was queued
            std::lock_guard lock(mutex);
            ++stats.droppedStale;
            continue;
          }
          // The first tile-level of a new frame: finish the old frame's message, start over.
          flush();
          std::lock_guard lock(storeMutex);
          sending = newest;
          sentTileLevels = 0;
          store.assign(std::size_t(sending.tiles().count()), {});
        }
        add(std::move(t));
      }
      if (builder.records() > 0 && !options.holdUntilComplete && Clock::now() >= batchDeadline()) flush();
      for (auto& r : requests) {
        // A snapshot covers everything queued before it was asked for; a held frame stays held.
        if (!options.holdUntilComplete) flush();
        r->reply.set_value(makeSnapshot(newest));
      }
    }
  }
};

Publisher::Publisher(PublisherOptions options) : m_impl(std::make_unique<Impl>(std::move(options))) {}
Publisher::~Publisher() = default;

std::string Publisher::endpoint() const { return m_impl->endpoint; }

void Publisher::beginFrame(std::uint64_t epoch, int width, int height, Refinement refinement) {
  refinement.validate();
  FrameInfo f;
  f.epoch = epoch;
  f.width = width;
  f.height = height;
  f.refinement = refinement;
  f.tileLevels = std::int64_t(f.tiles().count()) * refinement.levels;
  std::lock_guard lock(m_impl->mutex);
  // Spoil-first: whatever of an older frame is still queued will never be worth sending.
  std::size_t before = m_impl->queue.size();
  std::erase_if(m_impl->queue, [&](const QueuedTile& t) { return t.epoch < epoch; });
  m_impl->stats.droppedStale += before - m_impl->queue.size();
  m_impl->queuedBytes = 0;
  for (const QueuedTile& t : m_impl->queue) m_impl->queuedBytes += t.pixels.size();
  m_impl->queuedTileLevels = 0;
  m_impl->frame = f;
  ++m_impl->version;
}

void Publisher::deliver(const TileLevel& t) {
  const std::uint32_t pixelCount = std::uint32_t(t.fill ? t.width * t.height : t.pixelCount);
  QueuedTile q{t.epoch, std::uint16_t(t.tileX), std::uint16_t(t.tileY), std::uint8_t(t.level), t.fill,
               pixelCount, packPixels(t, m_impl->options.encode.format)};
  bool wake;
  {
    Impl& m = *m_impl;
    std::lock_guard lock(m.mutex);
    // Superseded already, or of no frame announced with beginFrame().
    if (t.epoch < m.frame.epoch || m.frame.width == 0) return;
    m.queuedBytes += q.pixels.size();
    if (t.epoch == m.frame.epoch) m.queuedTileLevels += t.fill ? m.frame.refinement.levels : 1;
    m.queue.push_back(std::move(q));
    // The sender waits for the first tile of a message, then for the message to be due.
    wake = m.senderIdle || m.queuedBytes >= m.options.maxBatchBytes || m.queuedTileLevels == m.frame.tileLevels;
  }
  if (wake) m_impl->wake.notify_one();
}

Publisher::Snapshot Publisher::snapshot() {
  auto request = std::make_shared<SnapshotRequest>();
  auto future = request->reply.get_future();
  {
    std::lock_guard lock(m_impl->mutex);
    m_impl->snapshotRequests.push_back(request);
  }
  m_impl->wake.notify_one();
  return future.get();
}

Publisher::Fetched Publisher::fetch(FetchCursor& cursor, std::size_t credit) {
  Impl& m = *m_impl;
  FrameInfo newest;
  {
    std::lock_guard lock(m.mutex);
    newest = m.frame;
  }
  Fetched out;
  out.epoch = newest.epoch;
  if (cursor.epoch != newest.epoch || cursor.levels.size() != std::size_t(newest.tiles().count())) {
    cursor.epoch = newest.epoch;
    cursor.levels.assign(newest.width > 0 ? std::size_t(newest.tiles().count()) : 0, 0);
    cursor.tileLevels = 0;
  }
  std::lock_guard lock(m.storeMutex);
  // Nothing of the newest frame published yet (or a newer one announced since): nothing to send.
  if (newest.width == 0 || m.sending.epoch != newest.epoch) return out;
  const int levels = newest.refinement.levels;
  MessageBuilder b(m.options.encode);
  auto start = [&] { b.begin(newest.header(MessageType::Fetched, 0)); };  // sequence 0: not of the stream
  auto finish = [&](bool last) {
    const bool complete = last && cursor.tileLevels == newest.tileLevels;
    out.messages.push_back(b.finish(complete ? kFlagFrameComplete : 0));
    out.bytes += out.messages.back().size();
  };
  start();
  std::size_t sentBefore = 0;  // bytes of the messages finished already
  bool full = false;
  for (int k = 0; k < levels && !full; ++k)
    for (std::size_t t = 0; t < m.store.size(); ++t) {
      const std::vector<QueuedTile>& have = m.store[t];
      std::uint8_t& sent = cursor.levels[t];
      // The tile's next level for this viewer, if it is level k and published; a fill is the
      // tile's only record and stands for every level.
      if (sent != k || have.size() <= std::size_t(k)) continue;
      const QueuedTile& q = have[std::size_t(k)];
      addRecord(b, q);
      const int n = q.fill ? levels : 1;
      sent = std::uint8_t(sent + n);
      cursor.tileLevels += n;
      if (sentBefore + b.bytes() >= credit) {
        full = true;
        break;
      }
      if (b.bytes() >= 256 * 1024) {
        sentBefore += b.bytes();
        finish(false);
        start();
      }
    }
  if (b.records() > 0) finish(true);
  out.complete = cursor.tileLevels == newest.tileLevels;
  return out;
}

void Publisher::skip(FetchCursor& cursor, std::uint64_t epoch) {
  FrameInfo newest;
  {
    std::lock_guard lock(m_impl->mutex);
    newest = m_impl->frame;
  }
  if (newest.epoch != epoch || newest.width == 0) return;
  cursor.epoch = epoch;
  cursor.levels.assign(std::size_t(newest.tiles().count()), std::uint8_t(newest.refinement.levels));
  cursor.tileLevels = newest.tileLevels;
}

std::uint64_t Publisher::version() const { return m_impl->version.load(); }

PublisherStats Publisher::stats() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->stats;
}

}  // namespace tilecast::transport
