#include "tilecast/transport/publisher.hpp"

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
  std::deque<std::shared_ptr<SnapshotRequest>> snapshotRequests;
  FrameInfo frame;  // the newest announced frame (guarded by mutex)
  bool stop = false;
  PublisherStats stats;  // guarded by mutex

  // Sender-thread state.
  FrameInfo sending;
  std::int64_t sentTileLevels = 0;  // a fill counts as all of its tile's levels
  std::uint64_t sequence = 0;
  // Per tile of the frame being sent, its packed levels so far (the snapshot store).
  std::vector<std::vector<QueuedTile>> store;
  std::vector<QueuedTile> unpublished;  // in the message being built
  MessageBuilder builder;
  Clock::time_point batchStart;
  double linkTokens = 0;
  Clock::time_point linkRefill = Clock::now();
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
    MessageHeader h;
    h.type = MessageType::Tiles;
    h.epoch = sending.epoch;
    h.sequence = sequence + 1;
    h.width = std::uint16_t(sending.width);
    h.height = std::uint16_t(sending.height);
    h.refinement = sending.refinement;
    builder.begin(h);
    batchStart = Clock::now();
  }

  // Holds the sender back to the emulated link's rate (the renderer is unaffected: it only queues).
  void throttle(std::size_t bytes) {
    const LinkEmulation& link = options.link;
    if (link.latencyMs > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(link.latencyMs));
    if (link.bytesPerSecond <= 0) return;
    auto now = Clock::now();
    linkTokens = std::min(linkTokens + std::chrono::duration<double>(now - linkRefill).count() * link.bytesPerSecond,
                          link.bytesPerSecond * 0.05);  // bursts of at most 50 ms worth
    linkRefill = now;
    linkTokens -= double(bytes);
    if (linkTokens < 0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(-linkTokens / link.bytesPerSecond));
      linkRefill = Clock::now();
      linkTokens = 0;
    }
  }

  void flush() {
    if (builder.records() == 0) return;
    const bool complete = sentTileLevels == sending.tileLevels;
    const std::size_t raw = builder.rawPixelBytes();
    const std::uint32_t records = builder.records();
    std::vector<std::uint8_t> bytes = builder.finish(complete ? kFlagFrameComplete : 0);
    throttle(bytes.size());
    // PUB never blocks: at the high-water mark it drops for that subscriber, who sees the gap.
    socket.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
    ++sequence;
    // The snapshot store holds exactly what has been published, up to `sequence`.
    const TileGrid tiles = sending.tiles();
    for (QueuedTile& t : unpublished) store[std::size_t(tiles.indexOf(t.tileX, t.tileY))].push_back(std::move(t));
    unpublished.clear();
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
    auto start = [&] {
      MessageHeader h;
      h.type = MessageType::Snapshot;
      h.epoch = sending.epoch;
      h.sequence = sequence;
      h.width = std::uint16_t(sending.width);
      h.height = std::uint16_t(sending.height);
      h.refinement = sending.refinement;
      b.begin(h);
    };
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
        auto deadline = batchStart + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double, std::milli>(options.maxBatchDelayMs));
        auto ready = [&] { return stop || !queue.empty() || !snapshotRequests.empty(); };
        if (builder.records() > 0 && !options.holdUntilComplete) wake.wait_until(lock, deadline, ready);
        else wake.wait(lock, ready);
        if (stop) return;
        batch.swap(queue);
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
          sending = newest;
          sentTileLevels = 0;
          store.assign(std::size_t(sending.tiles().count()), {});
        }
        add(std::move(t));
      }
      if (builder.records() > 0 && !options.holdUntilComplete &&
          Clock::now() - batchStart >= std::chrono::duration<double, std::milli>(options.maxBatchDelayMs))
        flush();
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
  m_impl->frame = f;
}

void Publisher::deliver(const TileLevel& t) {
  const std::uint32_t pixelCount = std::uint32_t(t.fill ? t.width * t.height : t.pixelCount);
  QueuedTile q{t.epoch, std::uint16_t(t.tileX), std::uint16_t(t.tileY), std::uint8_t(t.level), t.fill,
               pixelCount, packPixels(t, m_impl->options.encode.format)};
  {
    std::lock_guard lock(m_impl->mutex);
    // Superseded already, or of no frame announced with beginFrame().
    if (t.epoch < m_impl->frame.epoch || m_impl->frame.width == 0) return;
    m_impl->queue.push_back(std::move(q));
  }
  m_impl->wake.notify_one();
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

PublisherStats Publisher::stats() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->stats;
}

}  // namespace tilecast::transport
