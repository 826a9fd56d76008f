#include "tilecast/transport/subscriber.hpp"

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "zmq_context.hpp"

namespace tilecast::transport {

namespace {
using Clock = std::chrono::steady_clock;
using nlohmann::json;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Pending {
  json body;
  bool internalSnapshot = false;
  std::shared_ptr<std::promise<std::string>> reply;  // null for internal requests
  Clock::time_point sent;
};

// A reply that has not come in this long is given up (the server may have dropped it, or us).
constexpr double kReplyTimeoutMs = 3000;
}  // namespace

struct Subscriber::Impl {
  SubscriberOptions options;
  zmq::socket_t dealer, sub;
  std::string welcomeText;

  mutable std::mutex mutex;
  mutable std::condition_variable changed;
  std::deque<Pending> outbox;  // requests from the API, sent by the network thread
  ProgressiveImage image;
  SubscriberStats stats;
  std::mutex callbackMutex;  // held while the callback runs, and to replace it
  std::function<void(const ProgressiveImage&)> callback;
  std::map<std::uint64_t, Clock::time_point> requestedAt;  // epoch → when a set_* asked for it
  bool stopping = false;

  // Network-thread state.
  std::map<std::uint64_t, Pending> awaiting;  // by request id, which the server echoes
  std::uint64_t nextId = 1;
  std::uint64_t expectedEpoch = 0;  // the newest frame we know exists (welcome, ok replies)
  bool snapshotPending = false;
  bool needSnapshot = false;
  struct Held {
    Message message;
    std::size_t bytes;
  };
  std::vector<Held> buffered;  // stream messages held while a snapshot is on its way
  std::uint64_t lastSequence = 0;
  Clock::time_point frameRequested = Clock::now();
  Clock::time_point lastTiles = Clock::now();
  std::thread thread;

  explicit Impl(SubscriberOptions o)
      : options(std::move(o)), dealer(zmqContext(), zmq::socket_type::dealer), sub(zmqContext(), zmq::socket_type::sub) {
    dealer.set(zmq::sockopt::linger, 0);
    sub.set(zmq::sockopt::linger, 0);
    sub.set(zmq::sockopt::rcvhwm, options.receiveHighWaterMark);
    sub.set(zmq::sockopt::maxmsgsize, std::int64_t(options.limits.maxMessageBytes));
    dealer.connect(options.controlEndpoint);
    dealer.send(zmq::buffer(json({{"type", "hello"}, {"client", options.clientName}, {"id", 0}}).dump()));
    zmq::pollitem_t items[] = {{dealer.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(long(options.connectTimeoutMs)));
    zmq::message_t msg;
    if (!(items[0].revents & ZMQ_POLLIN) || !dealer.recv(msg, zmq::recv_flags::dontwait))
      throw std::runtime_error("subscriber: no answer from " + options.controlEndpoint);
    welcomeText = msg.to_string();
    json w = json::parse(welcomeText, nullptr, false);
    if (!w.is_object() || w.value("type", "") != "welcome" || !w.contains("pub") || !w["pub"].is_string())
      throw std::runtime_error("subscriber: unexpected reply to hello: " + welcomeText);
    if (!w.contains("version") || w["version"] != kVersion)
      throw std::runtime_error("subscriber: the server speaks protocol version " + w.value("version", json()).dump() +
                               ", this client " + std::to_string(kVersion));
    sub.set(zmq::sockopt::subscribe, "");
    sub.connect(w["pub"].get<std::string>());
    expectedEpoch = w.value("epoch", std::uint64_t(0));
    frameRequested = Clock::now();
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    thread.join();
  }

  void send(Pending p) {
    p.sent = Clock::now();
    const std::uint64_t id = nextId++;
    p.body["id"] = id;
    dealer.send(zmq::buffer(p.body.dump()), zmq::send_flags::dontwait);
    awaiting.emplace(id, std::move(p));
  }

  // Gives up on replies that never came, so a lost one cannot stall us: a snapshot is asked again.
  void expireReplies() {
    const auto now = Clock::now();
    for (auto it = awaiting.begin(); it != awaiting.end();) {
      if (msBetween(it->second.sent, now) < kReplyTimeoutMs) {
        ++it;
        continue;
      }
      if (it->second.internalSnapshot) snapshotPending = false;
      it = awaiting.erase(it);  // a user's request times out on its own future
    }
  }

  void askSnapshot() {
    if (snapshotPending) return;
    snapshotPending = true;
    send({json({{"type", "snapshot"}}), true, nullptr, {}});
    std::lock_guard lock(mutex);
    ++stats.snapshots;
  }

  // Applies a decoded message to the image; called with `mutex` held.
  void applyLocked(const Message& m, bool fromSnapshot, std::size_t wireBytes) {
    const MessageHeader& h = m.header;
    if (h.epoch < image.epoch()) {
      ++stats.staleDropped;
      return;
    }
    if (h.epoch > image.epoch() || image.width() == 0) {
      image = ProgressiveImage(h.epoch, h.width, h.height, h.refinement);
      stats.frame = {};
      stats.frame.epoch = h.epoch;
      auto it = requestedAt.find(h.epoch);
      frameRequested = it != requestedAt.end() ? it->second : frameRequested;
      requestedAt.erase(requestedAt.begin(), requestedAt.upper_bound(h.epoch));
    }
    const double before = image.fractionKnown();
    for (const TileRecord& r : m.records) {
      try {
        image.apply(r, fromSnapshot);
      } catch (const DecodeError&) {
        ++stats.malformed;  // out of order: a snapshot will restate the tile
        needSnapshot = true;
      }
      stats.frame.rawBytes += r.rawSize();  // a fill: the pixels of its whole tile
    }
    ++stats.frame.messages;
    stats.frame.bytes += wireBytes;
    const double now = msBetween(frameRequested, Clock::now());
    if (before == 0 && image.pixelsKnown() > 0) stats.frame.firstPixelMs = now;
    if (before < 0.3 && image.fractionKnown() >= 0.3) stats.frame.pixels30Ms = now;
    if (image.complete() && stats.frame.completeMs < 0) stats.frame.completeMs = now;
  }
  void deliver(const Message& m, bool fromSnapshot, std::size_t wireBytes) {
    std::lock_guard calling(callbackMutex);  // onUpdate() waits for a call in progress
    {
      std::lock_guard lock(mutex);
      applyLocked(m, fromSnapshot, wireBytes);
    }
    changed.notify_all();
    if (options.onMessage) options.onMessage(m, fromSnapshot, wireBytes);
    // Only this thread writes `image`, so the callback may read it without the lock (and
    // without a copy per message).
    if (callback) callback(image);
  }

  void onStream(zmq::message_t& raw) {
    Message m;
    try {
      m = decodeMessage({static_cast<const std::uint8_t*>(raw.data()), raw.size()}, options.limits);
    } catch (const DecodeError&) {
      std::lock_guard lock(mutex);
      ++stats.malformed;
      return;
    }
    lastTiles = Clock::now();
    {
      std::lock_guard lock(mutex);
      ++stats.messages;
      stats.bytes += raw.size();
    }
    if (lastSequence != 0 && m.header.sequence != lastSequence + 1 && m.header.sequence > lastSequence) {
      std::lock_guard lock(mutex);
      ++stats.gaps;
      needSnapshot = true;
    }
    lastSequence = std::max(lastSequence, m.header.sequence);
    if (snapshotPending || needSnapshot) {
      buffered.push_back({std::move(m), raw.size()});
      return;
    }
    deliver(m, false, raw.size());
  }

  void onSnapshot(std::vector<zmq::message_t>& frames) {
    snapshotPending = false;
    json head = json::parse(frames[0].to_string(), nullptr, false);
    const std::uint64_t seq = head.is_object() ? head.value("sequence", std::uint64_t(0)) : 0;
    for (std::size_t i = 1; i < frames.size(); ++i) {
      try {
        Message m = decodeMessage({static_cast<const std::uint8_t*>(frames[i].data()), frames[i].size()}, options.limits);
        if (m.header.type != MessageType::Snapshot) throw DecodeError("snapshot part is not a snapshot message");
        deliver(m, true, frames[i].size());
      } catch (const DecodeError&) {
        std::lock_guard lock(mutex);
        ++stats.malformed;
      }
    }
    // Stream messages newer than the snapshot now apply, in order; a hole among them needs
    // another snapshot.
    std::vector<Held> held;
    held.swap(buffered);
    std::uint64_t expect = seq + 1;
    for (Held& h : held) {
      if (h.message.header.sequence <= seq) continue;
      if (h.message.header.sequence != expect) needSnapshot = true;
      if (needSnapshot) {
        buffered.push_back(std::move(h));
        continue;
      }
      deliver(h.message, false, h.bytes);
      expect = h.message.header.sequence + 1;
    }
    if (seq > lastSequence) lastSequence = seq;
  }

  void onReply(std::vector<zmq::message_t>& frames) {
    if (frames.empty()) return;
    std::string text = frames[0].to_string();
    json r = json::parse(text, nullptr, false);
    if (!r.is_object() || !r.contains("id") || !r["id"].is_number_unsigned()) return;  // not ours
    auto it = awaiting.find(r["id"].get<std::uint64_t>());
    if (it == awaiting.end()) return;  // expired already
    Pending p = std::move(it->second);
    awaiting.erase(it);
    if (p.internalSnapshot) return onSnapshot(frames);
    if (r.value("type", "") == "ok" && r.contains("epoch") && r["epoch"].is_number_unsigned()) {
      const std::uint64_t epoch = r["epoch"].get<std::uint64_t>();
      expectedEpoch = std::max(expectedEpoch, epoch);
      std::lock_guard lock(mutex);
      requestedAt.emplace(epoch, p.sent);
    }
    r.erase("id");
    if (p.reply) p.reply->set_value(r.dump());
  }

  void run() {
    askSnapshot();
    for (;;) {
      {
        std::lock_guard lock(mutex);
        if (stopping) return;
        while (!outbox.empty()) {
          // Sent under the lock is fine: dontwait, and the DEALER is ours alone.
          send(std::move(outbox.front()));
          outbox.pop_front();
        }
      }
      zmq::pollitem_t items[] = {{sub.handle(), 0, ZMQ_POLLIN, 0}, {dealer.handle(), 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 2, std::chrono::milliseconds(5));
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        continue;  // interrupted by a signal: poll again
      }
      if (items[0].revents & ZMQ_POLLIN) {
        zmq::message_t raw;
        while (sub.recv(raw, zmq::recv_flags::dontwait)) onStream(raw);
      }
      if (items[1].revents & ZMQ_POLLIN) {
        std::vector<zmq::message_t> frames;
        while (zmq::recv_multipart(dealer, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
          onReply(frames);
          frames.clear();
        }
      }
      expireReplies();
      bool behind;
      {
        std::lock_guard lock(mutex);
        // Incomplete, or a newer frame exists that we have seen nothing of (its messages may
        // have gone out before our subscription took effect).
        behind = !image.complete() || image.epoch() < expectedEpoch;
      }
      if (behind && msBetween(lastTiles, Clock::now()) > options.idleRepairMs) {
        needSnapshot = true;
        lastTiles = Clock::now();
      }
      if (needSnapshot && !snapshotPending) {
        needSnapshot = false;
        askSnapshot();
      }
    }
  }
};

Subscriber::Subscriber(SubscriberOptions options) : m_impl(std::make_unique<Impl>(std::move(options))) {}
Subscriber::~Subscriber() = default;

std::string Subscriber::request(const std::string& body, double timeoutMs) {
  auto promise = std::make_shared<std::promise<std::string>>();
  auto future = promise->get_future();
  {
    std::lock_guard lock(m_impl->mutex);
    json parsed = json::parse(body, nullptr, false);
    if (!parsed.is_object()) throw std::invalid_argument("subscriber: a request must be a JSON object: " + body);
    m_impl->outbox.push_back({std::move(parsed), false, promise, {}});
  }
  if (future.wait_for(std::chrono::duration<double, std::milli>(timeoutMs)) != std::future_status::ready)
    throw std::runtime_error("subscriber: no reply to " + body);
  return future.get();
}

std::uint64_t Subscriber::setCamera(double az, double el, double zoom) {
  std::string reply = request(json({{"type", "set_camera"}, {"azimuth", az}, {"elevation", el}, {"zoom", zoom}}).dump());
  json r = json::parse(reply, nullptr, false);
  if (!r.is_object() || r.value("type", "") != "ok") throw std::runtime_error("subscriber: set_camera failed: " + reply);
  return r["epoch"].get<std::uint64_t>();
}

bool Subscriber::waitForComplete(std::uint64_t minEpoch, double timeoutMs) const {
  std::unique_lock lock(m_impl->mutex);
  return m_impl->changed.wait_for(lock, std::chrono::duration<double, std::milli>(timeoutMs), [&] {
    return m_impl->image.epoch() >= minEpoch && m_impl->image.complete();
  });
}

ProgressiveImage Subscriber::image() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->image;
}

SubscriberStats Subscriber::stats() const {
  std::lock_guard lock(m_impl->mutex);
  return m_impl->stats;
}

std::string Subscriber::welcome() const { return m_impl->welcomeText; }

void Subscriber::onUpdate(std::function<void(const ProgressiveImage&)> callback) {
  std::lock_guard lock(m_impl->callbackMutex);
  m_impl->callback = std::move(callback);
}

}  // namespace tilecast::transport
