#include "tilecast/transport/subscriber.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "wake_pipe.hpp"
#include "zmq_context.hpp"

namespace tilecast::transport {

namespace {
using Clock = std::chrono::steady_clock;
using nlohmann::json;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Pending {
  enum class Kind { User, Snapshot, Fetch };
  Pending(json b, Kind k, std::shared_ptr<std::promise<std::string>> r = nullptr)
      : body(std::move(b)), kind(k), reply(std::move(r)) {}
  json body;
  Kind kind = Kind::User;
  std::shared_ptr<std::promise<std::string>> reply;  // null for internal requests
  double timeoutMs = 0;     // given up after this long (0: kReplyTimeoutMs)
  std::size_t credit = 0;   // a fetch's
  Clock::time_point sent;
};

// A reply that has not come in this long is given up (the server may have dropped it, or us),
// unless the link as measured needs longer for what is in flight ahead of it.
constexpr double kReplyTimeoutMs = 3000;
double givesUpAfterMs(const Pending& p) { return p.timeoutMs > 0 ? p.timeoutMs : kReplyTimeoutMs; }
// How long a fetch may wait at the server for tiles: a viewer on the per-viewer path always has
// one such fetch out, so a new frame's first tiles leave the server as soon as they are published.
constexpr double kFetchWaitMs = 1000;
// What a fetch costs the link beyond its tiles, about: the request and its packet headers, the
// reply's head and framing (CURVE adds 34 bytes to every frame), the headers of the reply's last,
// partly filled packet. Measured on a 100 KB/s link: 330–420 bytes a fetch.
constexpr double kFetchOverheadBytes = 400;
// Stream messages handled before the network thread looks at the control socket again: a flood
// of tiles must not keep a snapshot reply (or a user's request) waiting.
constexpr int kStreamMessagesPerTurn = 64;
// The network thread sleeps until a socket or the wake pipe has something, or its next deadline
// (pollTimeout); never longer than this, so a wait it does not know of is late by at most that.
constexpr double kMaxPollMs = 250;

// "tcp://HOST:PORT" or "ipc://..."; anything else is a user's mistake worth a clear message.
void checkEndpoint(const std::string& endpoint) {
  const bool tcp = endpoint.rfind("tcp://", 0) == 0, ipc = endpoint.rfind("ipc://", 0) == 0;
  const auto colon = endpoint.rfind(':');
  if (ipc || (tcp && colon > 5 && colon + 1 < endpoint.size())) return;
  throw std::invalid_argument("endpoint '" + endpoint + "': expected tcp://HOST:PORT" +
                              (!tcp && colon != std::string::npos ? " (did you mean tcp://" + endpoint + "?)" : ""));
}

// A tile endpoint bound to every interface (an older server's welcome) is reached at the host
// the control endpoint names.
std::string reachable(const std::string& pub, const std::string& control) {
  for (const char* wildcard : {"tcp://0.0.0.0:", "tcp://*:", "tcp://[::]:"}) {
    const std::string w = wildcard;
    if (pub.rfind(w, 0) == 0) return control.substr(0, control.rfind(':') + 1) + pub.substr(w.size());
  }
  return pub;
}

bool sameGeometry(const MessageHeader& a, const ProgressiveImage& image) {
  return a.width == image.width() && a.height == image.height() && a.refinement == image.refinement();
}

// A steady-clock moment on the system clock, in ms since 1970.
double unixMs(Clock::time_point t) {
  const auto sys = std::chrono::system_clock::now() - std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                                          Clock::now() - t);
  return std::chrono::duration<double, std::milli>(sys.time_since_epoch()).count();
}

std::size_t totalBytes(const std::vector<zmq::message_t>& frames, std::size_t from) {
  std::size_t n = 0;
  for (std::size_t i = from; i < frames.size(); ++i) n += frames[i].size();
  return n;
}

}  // namespace

Delivery parseDelivery(const std::string& name) {
  if (name == "stream") return Delivery::Stream;
  if (name == "fetch") return Delivery::Fetch;
  if (name == "auto") return Delivery::Auto;
  throw std::invalid_argument("delivery: expected stream, fetch or auto, got '" + name + "'");
}

const char* toString(Delivery d) { return d == Delivery::Stream ? "stream" : d == Delivery::Fetch ? "fetch" : "auto"; }

struct Subscriber::Impl {
  SubscriberOptions options;
  zmq::socket_t dealer, sub;
  std::string welcomeText;

  mutable std::mutex mutex;
  mutable std::condition_variable changed;
  std::deque<Pending> outbox;  // requests from the API, sent by the network thread
  WakePipe wake{"subscriber"};  // a request or stopping wakes the network thread: a request leaves at once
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
  bool repairFailed = false;  // something since the last snapshot reply did not fit
  double backoffMs = 0;       // before the next snapshot request; 0 after one that repaired
  Clock::time_point nextSnapshotAt = Clock::now();
  struct Held {
    Message message;
    std::size_t wireBytes, decodedBytes;
  };
  std::vector<Held> buffered;  // stream messages held while a snapshot is on its way
  std::size_t bufferedBytes = 0;
  std::uint64_t lastSequence = 0;
  Clock::time_point frameRequested = Clock::now();
  Clock::time_point lastTiles = Clock::now();
  // The per-viewer path.
  bool fetching = false;
  int fetchesOut = 0;
  bool fetchRestart = false;  // the next fetch asks the server to send the frame from the start
  bool lastFetchFull = false; // the last reply reached its credit: more is waiting at the server
  double rate = 0;            // bytes per second, as the probe, then fetch replies or the stream measured it; 0: not yet
  double probeRate = 0;
  double probeRoundTripMs = 0;       // the probe's alone: the stream's samples are lower where rendering sets the pace
  std::size_t credit = 0;
  bool fetchedOnce = false;
  bool lastFetchComplete = false;  // the last reply left this viewer with the whole frame
  bool inFullRun = false;  // the replies since fullRunStart were all full
  Clock::time_point fullRunStart{};
  std::size_t fullRunBytes = 0;
  std::uint64_t welcomeEpoch = 0;
  // Of the stream so far; until one is seen, the server's default batch (64 KiB) is assumed.
  std::size_t largestMessage = 64 * 1024;
  std::size_t frameBytes = 0;      // of the stream's current frame so far
  std::thread thread;

  explicit Impl(SubscriberOptions o)
      : options(std::move(o)), dealer(zmqContext(), zmq::socket_type::dealer), sub(zmqContext(), zmq::socket_type::sub) {
    checkEndpoint(options.controlEndpoint);
    for (zmq::socket_t* s : {&dealer, &sub}) {
      s->set(zmq::sockopt::linger, 0);
      if (options.curve) {
        s->set(zmq::sockopt::curve_serverkey, options.curve->serverPublicKey);
        s->set(zmq::sockopt::curve_publickey, options.curve->key.publicKey);
        s->set(zmq::sockopt::curve_secretkey, options.curve->key.secretKey);
      }
    }
    sub.set(zmq::sockopt::rcvhwm, options.receiveHighWaterMark);
    if (options.receiveBufferBytes > 0) sub.set(zmq::sockopt::rcvbuf, options.receiveBufferBytes);
    sub.set(zmq::sockopt::maxmsgsize, std::int64_t(options.limits.maxMessageBytes));
    dealer.set(zmq::sockopt::maxmsgsize, std::int64_t(options.limits.maxMessageBytes) * 4);
    dealer.connect(options.controlEndpoint);
    dealer.send(zmq::buffer(
        json({{"type", "hello"}, {"client", options.clientName}, {"version", kVersion}, {"id", 0}}).dump()));
    zmq::pollitem_t items[] = {{dealer.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(long(options.connectTimeoutMs)));
    zmq::message_t msg;
    if (!(items[0].revents & ZMQ_POLLIN) || !dealer.recv(msg, zmq::recv_flags::dontwait))
      throw std::runtime_error("subscriber: no answer from " + options.controlEndpoint + " within " +
                               std::to_string(long(options.connectTimeoutMs)) + " ms (is a server running there? " +
                               (options.curve ? "Does it know this client's key, and is the server key its own?"
                                              : "A server started with --key answers only clients with a key.") +
                               ")");
    welcomeText = msg.to_string();
    json w = json::parse(welcomeText, nullptr, false);
    if (w.is_object() && w.value("type", "") == "error")
      throw std::runtime_error("subscriber: the server refused hello: " + w.value("message", welcomeText));
    if (!w.is_object() || w.value("type", "") != "welcome" || !w.contains("pub") || !w["pub"].is_string())
      throw std::runtime_error("subscriber: unexpected reply to hello: " + welcomeText.substr(0, 200));
    if (!w.contains("version") || w["version"] != kVersion)
      throw std::runtime_error("subscriber: the server speaks protocol version " + w.value("version", json()).dump() +
                               ", this client " + std::to_string(kVersion) + "; use a viewer and server of one version");
    // Auto starts on the stream where a probe finds the link fast, else on the per-viewer path.
    // The probe also sets the first timeouts on the stream (idle repair, snapshot replies) and
    // the first fetch credit.
    if (options.probeLink) rate = probeRate = probeLink();
    // On the per-viewer path the SUB stays connected but subscribes to nothing: no byte of the
    // stream takes this viewer's link.
    // Far away, even a fast link starts by fetching: a subscription takes a round trip to reach
    // the server, and a camera changed at once would have its first messages published before
    // that (repaired only by a snapshot); after a frame fetched fast, Auto streams.
    fetching = options.delivery == Delivery::Fetch ||
               (options.delivery == Delivery::Auto &&
                (rate < options.streamAboveBytesPerSecond || probeRoundTripMs > options.streamWithinRoundTripMs));
    stats.linkBytesPerSecond = rate;
    stats.roundTripMs = probeRoundTripMs;
    stats.fetchesAtOnce = fetchesWanted();
    credit = std::clamp(replyBytes(), options.fetchMinCredit, options.fetchMaxCredit);
    if (!fetching) sub.set(zmq::sockopt::subscribe, "");
    sub.connect(reachable(w["pub"].get<std::string>(), options.controlEndpoint));
    stats.fetching = fetching;
    expectedEpoch = welcomeEpoch = w.value("epoch", std::uint64_t(0));
    frameRequested = Clock::now();
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    wake.wake();
    thread.join();
  }

  // The link's rate from probe replies (docs/PROTOCOL.md, "probe"): an empty one for the round
  // trip (the hello's includes setting the connection up), then 8 KB, then 64 KB if that came
  // fast, each timed less the round trip. 0 if the server does not answer in time.
  double probeLink() {
    double estimate = 0, roundTripMs = 0;
    for (std::size_t bytes : {std::size_t(0), std::size_t(8 * 1024), std::size_t(64 * 1024)}) {
      const auto sent = Clock::now();
      dealer.send(zmq::buffer(json({{"type", "probe"}, {"bytes", bytes}, {"id", 0}}).dump()));
      zmq::pollitem_t items[] = {{dealer.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(long(options.connectTimeoutMs)));
      zmq::message_t reply;
      if (!(items[0].revents & ZMQ_POLLIN) || !dealer.recv(reply, zmq::recv_flags::dontwait)) return 0;
      // A transfer too short to time (under 0.1 ms beyond the round trip) gives a lower bound.
      const double ms = std::max(msBetween(sent, Clock::now()) - roundTripMs, 0.1);
      const json r = json::parse(reply.to_string(), nullptr, false);
      if (!r.is_object() || r.value("type", "") != "probe") return 0;  // not a server that probes: no estimate
      if (bytes == 0) {
        roundTripMs = probeRoundTripMs = msBetween(sent, Clock::now());
        continue;
      }
      estimate = double(reply.size()) * 1000.0 / ms;
      // Slower than 1 MB/s: the first probe says enough, and the second would cost the link.
      if (estimate < 1e6) break;
    }
    return estimate;
  }

  void send(Pending p) {
    p.sent = Clock::now();
    const std::uint64_t id = nextId++;
    p.body["id"] = id;
    dealer.send(zmq::buffer(p.body.dump()), zmq::send_flags::dontwait);
    awaiting.emplace(id, std::move(p));
  }

  // How long to wait for a reply that has `bytes` in flight ahead of it, on the link as measured.
  double replyTimeoutFor(std::size_t bytes) const {
    const double r = std::max(rate, probeRate);
    return std::max(kReplyTimeoutMs, r > 0 ? 4000.0 * double(bytes) / r : 0.0);
  }

  // Gives up on replies that never came, so a lost one cannot stall us: a snapshot (or, on the
  // per-viewer path, the frame from the start) is asked again.
  void expireReplies() {
    const auto now = Clock::now();
    for (auto it = awaiting.begin(); it != awaiting.end();) {
      const Pending& p = it->second;
      if (msBetween(p.sent, now) < givesUpAfterMs(p)) {
        ++it;
        continue;
      }
      if (p.kind == Pending::Kind::Snapshot) snapshotPending = false;
      if (p.kind == Pending::Kind::Fetch) {
        --fetchesOut;
        fetchRestart = true;  // what it carried is lost to us, not to the server's cursor
      }
      it = awaiting.erase(it);  // a user's request times out on its own future
    }
  }

  // How many fetches to keep out while replies come back full. Two keep the link busy while one
  // is on its way. One of twice the size halves the fetches, saving a fetch's overhead every two
  // replies' worth, but leaves the link idle for a round trip between replies, and the previews
  // come half as often (the frame completes sooner; 30 % of it comes later by up to a reply's
  // time). One, then, only where the saving is worth that: a fetch's overhead is at least 2 % of
  // a reply of fetchTargetMs (slower than 200 KB/s at 100 ms), so the finished image comes at
  // least 1 % sooner, and a round trip carries less than that overhead (nearby: 100 KB/s and
  // 3 ms is 300 bytes). Two elsewhere, or where the round trip is unknown (no probe).
  int fetchesWanted() const {
    const double r = std::max(rate, probeRate);
    const bool slow = r * options.fetchTargetMs / 1000.0 <= 50 * kFetchOverheadBytes;
    return slow && probeRoundTripMs > 0 && r > 0 && r * probeRoundTripMs / 1000.0 < kFetchOverheadBytes ? 1 : 2;
  }

  // A reply's bytes at the measured rate: the fetches out carry about 2 × fetchTargetMs of the
  // link between them, which is what any control reply waits behind.
  std::size_t replyBytes() const {
    return std::size_t(rate * options.fetchTargetMs * (2.0 / fetchesWanted()) / 1000.0);
  }

  // Keeps fetches out: one waiting at the server for new tiles, fetchesWanted() while replies
  // come back full.
  void pumpFetches() {
    const int want = lastFetchFull ? fetchesWanted() : 1;
    while (fetchesOut < want) {
      // The first fetch, and one sent when the last reply completed its frame, waits for the
      // next frame: a small one brings its first tiles soonest; the credit goes to those after.
      const std::size_t ask = !fetchedOnce || lastFetchComplete ? options.fetchMinCredit : credit;
      json body = {{"type", "fetch"}, {"credit", ask}, {"waitMs", kFetchWaitMs}};
      // A viewer that does not want the frame on the server when it joined (it changes the
      // camera at once, or follows the next one) skips it: nothing of it takes the link.
      if (!fetchedOnce && !options.snapshotOnJoin) body["skip"] = welcomeEpoch;
      fetchedOnce = true;
      if (fetchRestart) {
        body["restart"] = true;
        fetchRestart = false;
        std::lock_guard lock(mutex);
        ++stats.fetchRestarts;
      }
      Pending p{std::move(body), Pending::Kind::Fetch, nullptr};
      p.credit = ask;
      p.timeoutMs = kFetchWaitMs + replyTimeoutFor(credit * std::size_t(fetchesOut + 1));
      send(std::move(p));
      ++fetchesOut;
      std::lock_guard lock(mutex);
      ++stats.fetches;
    }
  }

  void setFetching(bool on) {
    if (on == fetching) return;
    fetching = on;
    if (on) {
      sub.set(zmq::sockopt::unsubscribe, "");
      needSnapshot = false;
    } else {
      sub.set(zmq::sockopt::subscribe, "");
      lastSequence = 0;  // the stream's next message is where we start from, not a gap
      lastTiles = Clock::now();
    }
    std::lock_guard lock(mutex);
    stats.fetching = on;
    ++stats.switches;
  }

  void onFetched(std::vector<zmq::message_t>& frames, const Pending& p, const json& head) {
    const auto now = Clock::now();
    if (head.value("type", "") != "tiles") {
      // An error: the server cannot serve this path (it says why); follow the stream instead.
      std::lock_guard lock(mutex);
      ++stats.malformed;
      if (options.delivery != Delivery::Stream) {
        fetching = false;
        stats.fetching = false;
        sub.set(zmq::sockopt::subscribe, "");
      }
      return;
    }
    const std::size_t bytes = totalBytes(frames, 1);
    const json waited = head.value("waitedMs", json(0));
    const double waitedMs = waited.is_number() ? waited.get<double>() : 0;
    // A full reply (it reached its credit) means more was waiting: the link, not the renderer,
    // set its pace. Over a run of full replies, their bytes over the time since the run's first
    // request is the link's rate (an RTT low at first). Per reply it would not do: replies that
    // arrive together (one read of the socket, a relay's burst) would seem infinitely fast.
    const bool full = bytes >= p.credit && waitedMs < 1.0;
    if (full) {
      if (!inFullRun) fullRunStart = p.sent, fullRunBytes = 0;
      inFullRun = true;
      fullRunBytes += bytes;
      // Under a millisecond is not measured: the rate is then at least this (a lower bound).
      rate = double(fullRunBytes) * 1000.0 / std::max(msBetween(fullRunStart, now), 1.0);
    } else {
      inFullRun = false;
    }
    lastFetchFull = full;
    lastFetchComplete = head.value("complete", false);
    // Slow start: twice the credit after a full reply, up to replyBytes() at the measured rate.
    if (full) {
      credit = std::min(2 * credit, options.fetchMaxCredit);
      if (rate > 0) credit = std::min(credit, std::max(options.fetchMinCredit, replyBytes()));
    }
    {
      std::lock_guard lock(mutex);
      stats.linkBytesPerSecond = rate;
      stats.fetchesAtOnce = fetchesWanted();
    }
    deliverParts(frames, MessageType::Fetched);
    // Auto: a frame that came this fast comes as fast on the stream, which costs the server
    // nothing per viewer.
    if (options.delivery == Delivery::Auto && head.value("complete", false) && fetching &&
        rate >= options.streamAboveBytesPerSecond)
      setFetching(false);
  }

  void askSnapshot() {
    if (snapshotPending || Clock::now() < nextSnapshotAt) return;
    snapshotPending = true;
    needSnapshot = false;
    Pending p{json({{"type", "snapshot"}}), Pending::Kind::Snapshot, nullptr};
    // A snapshot restates the frame: on a slow link it takes that long to come.
    p.timeoutMs = replyTimeoutFor(std::max<std::size_t>(frameBytes, 256 * 1024));
    send(std::move(p));
    std::lock_guard lock(mutex);
    ++stats.snapshots;
  }

  // Silence on the stream longer than this while behind means a message was lost: at least
  // idleRepairMs, and on a slow link the time two of its largest messages take.
  double idleRepairAfterMs() const {
    const double r = std::max(rate, probeRate);
    return std::max(options.idleRepairMs, r > 0 ? 2000.0 * double(largestMessage) / r : 0.0);
  }

  // After a snapshot reply: a repair that did not hold (its records, or the stream after it, did
  // not fit) makes the next request wait, twice as long each time; one that held resets the wait.
  void scheduleNextSnapshot() {
    backoffMs = repairFailed ? std::clamp(backoffMs * 2, options.snapshotBackoffMinMs, options.snapshotBackoffMaxMs) : 0;
    nextSnapshotAt = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double, std::milli>(backoffMs));
    repairFailed = false;
  }

  void rejected() {
    ++stats.malformed;  // called with `mutex` held
    needSnapshot = true;  // on the per-viewer path: the frame again from the start
    repairFailed = true;
  }

  // Applies a decoded message to the image; called with `mutex` held.
  void applyLocked(const Message& m, bool fromSnapshot, std::size_t wireBytes) {
    const MessageHeader& h = m.header;
    if (h.epoch < image.epoch()) {
      ++stats.staleDropped;
      return;
    }
    if (h.epoch == image.epoch() && image.width() != 0 && !sameGeometry(h, image)) {
      // Of this frame, yet of another size or refinement: not to be applied to this frame's tiles.
      rejected();
      return;
    }
    if (h.epoch > image.epoch() || image.width() == 0) {
      try {
        image = ProgressiveImage(h.epoch, h.width, h.height, h.refinement);
      } catch (const std::invalid_argument&) {
        rejected();
        return;
      }
      stats.frame = {};
      stats.frame.epoch = h.epoch;
      auto it = requestedAt.find(h.epoch);
      frameRequested = it != requestedAt.end() ? it->second : frameRequested;
      if (it != requestedAt.end()) stats.frame.requestedUnixMs = unixMs(it->second);
      requestedAt.erase(requestedAt.begin(), requestedAt.upper_bound(h.epoch));
    }
    const double before = image.fractionKnown();
    for (const TileRecord& r : m.records) {
      try {
        image.apply(r, fromSnapshot);
      } catch (const DecodeError&) {
        rejected();  // out of order, or not of this frame: a snapshot will restate the tile
      }
      stats.frame.rawBytes += r.rawSize();  // a fill: the pixels of its whole tile
    }
    ++stats.frame.messages;
    stats.frame.bytes += wireBytes;
    const double now = msBetween(frameRequested, Clock::now());
    if (before == 0 && image.pixelsKnown() > 0) stats.frame.firstPixelMs = now;
    if (before < 0.3 && image.fractionKnown() >= 0.3) stats.frame.pixels30Ms = now;
    if (image.complete() && stats.frame.completeMs < 0) {
      stats.frame.completeMs = now;
      stats.frame.completeUnixMs = unixMs(Clock::now());
    }
  }
  void deliver(const Message& m, bool fromSnapshot, std::size_t wireBytes) {
    std::lock_guard calling(callbackMutex);  // onUpdate() waits for a call in progress
    bool complete;
    {
      std::lock_guard lock(mutex);
      applyLocked(m, fromSnapshot, wireBytes);
      complete = image.complete();
    }
    // Only waitForComplete waits on `changed`: it is woken when there is a complete frame to see,
    // not at every message.
    if (complete) changed.notify_all();
    if (options.onMessage) options.onMessage(m, fromSnapshot, wireBytes);
    // Only this thread writes `image`, so the callback may read it without the lock (and
    // without a copy per message).
    if (callback) callback(image);
  }

  static std::size_t decodedBytes(const Message& m) {
    std::size_t n = sizeof(Message) + m.records.size() * sizeof(TileRecord);
    for (const TileRecord& r : m.records) n += r.pixels.size();
    return n;
  }

  // Holds a stream message until the snapshot is in. Past the bound everything held is dropped:
  // the next snapshot restates all of it anyway.
  void hold(Message m, std::size_t wireBytes) {
    const std::size_t bytes = decodedBytes(m);
    if (buffered.size() + 1 > options.maxBufferedMessages || bufferedBytes + bytes > options.maxBufferedBytes) {
      buffered.clear();
      buffered.shrink_to_fit();
      bufferedBytes = 0;
      needSnapshot = true;
      std::lock_guard lock(mutex);
      ++stats.bufferOverflows;
      return;
    }
    bufferedBytes += bytes;
    buffered.push_back({std::move(m), wireBytes, bytes});
    std::lock_guard lock(mutex);
    stats.maxBufferedBytes = std::max(stats.maxBufferedBytes, bufferedBytes);
  }

  void onStream(zmq::message_t& raw) {
    if (fetching) return;  // queued before we unsubscribed: the fetch path has the frame
    Message m;
    try {
      m = decodeMessage({static_cast<const std::uint8_t*>(raw.data()), raw.size()}, options.limits);
      if (m.header.type != MessageType::Tiles) throw DecodeError("tile message: a snapshot part on the tile stream");
    } catch (const DecodeError&) {
      std::lock_guard lock(mutex);
      ++stats.malformed;
      return;
    }
    // The stream's rate, from this message's bytes over the time since the previous one (or
    // since the frame was asked for): a lower bound where rendering sets the pace, which only
    // makes the waits below longer.
    const auto arrived = Clock::now();
    const double sinceMs = msBetween(std::max(lastTiles, frameRequested), arrived);
    if (sinceMs >= 1.0 && sinceMs < 10000) {  // messages read together say nothing of the rate
      const double sample = double(raw.size()) * 1000.0 / sinceMs;
      rate = rate > 0 ? 0.7 * rate + 0.3 * sample : sample;
    }
    largestMessage = std::max(largestMessage, raw.size());
    lastTiles = arrived;
    {
      std::lock_guard lock(mutex);
      ++stats.messages;
      stats.bytes += raw.size();
      stats.linkBytesPerSecond = rate;
      frameBytes = stats.frame.bytes;
    }
    if (lastSequence != 0 && m.header.sequence != lastSequence + 1 && m.header.sequence > lastSequence) {
      {
        std::lock_guard lock(mutex);
        ++stats.gaps;
      }
      // Auto: the stream drops messages for this viewer, so its link cannot keep up with it.
      if (options.delivery == Delivery::Auto) return setFetching(true);
      needSnapshot = true;
    }
    lastSequence = std::max(lastSequence, m.header.sequence);
    if (snapshotPending || needSnapshot) return hold(std::move(m), raw.size());
    deliver(m, false, raw.size());
  }

  // Decodes and applies frames 1 … of a multipart reply, each a message of `type` (a snapshot's
  // records restate tiles, a fetch's follow on from what the viewer has); one that does not
  // decode or fit is rejected, the others apply.
  void deliverParts(const std::vector<zmq::message_t>& frames, MessageType type) {
    for (std::size_t i = 1; i < frames.size(); ++i) {
      try {
        Message m = decodeMessage({static_cast<const std::uint8_t*>(frames[i].data()), frames[i].size()}, options.limits);
        if (m.header.type != type) throw DecodeError("reply part: a message of another type than the reply's");
        deliver(m, type == MessageType::Snapshot, frames[i].size());
      } catch (const DecodeError&) {
        std::lock_guard lock(mutex);
        rejected();
      }
    }
  }

  void onSnapshot(std::vector<zmq::message_t>& frames) {
    snapshotPending = false;
    json head = json::parse(frames[0].to_string(), nullptr, false);
    const json seqJson = head.is_object() ? head.value("sequence", json()) : json();
    const std::uint64_t seq = seqJson.is_number_unsigned() ? seqJson.get<std::uint64_t>() : 0;
    deliverParts(frames, MessageType::Snapshot);
    // Stream messages newer than the snapshot now apply, in order; a hole among them needs
    // another snapshot.
    std::vector<Held> held;
    held.swap(buffered);
    bufferedBytes = 0;
    std::uint64_t expect = seq + 1;
    for (Held& h : held) {
      if (h.message.header.sequence <= seq) continue;
      if (h.message.header.sequence != expect) needSnapshot = true;
      if (needSnapshot) {
        hold(std::move(h.message), h.wireBytes);
        continue;
      }
      deliver(h.message, false, h.wireBytes);
      expect = h.message.header.sequence + 1;
    }
    if (seq > lastSequence) lastSequence = seq;
    scheduleNextSnapshot();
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
    if (p.kind == Pending::Kind::Fetch) {
      --fetchesOut;
      return onFetched(frames, p, r);
    }
    if (p.kind == Pending::Kind::Snapshot) {
      if (r.value("type", "") == "snapshot") return onSnapshot(frames);
      snapshotPending = false;  // an error reply: try again later
      repairFailed = true;
      scheduleNextSnapshot();
      return;
    }
    if (r.value("type", "") == "ok" && r.contains("epoch") && r["epoch"].is_number_unsigned()) {
      const std::uint64_t epoch = r["epoch"].get<std::uint64_t>();
      expectedEpoch = std::max(expectedEpoch, epoch);
      std::lock_guard lock(mutex);
      requestedAt.emplace(epoch, p.sent);
    }
    r.erase("id");
    if (p.reply) p.reply->set_value(r.dump(-1, ' ', false, json::error_handler_t::replace));
  }

  // Incomplete, or a newer frame exists that we have seen nothing of (its messages may have gone
  // out before our subscription took effect).
  bool behind() const {
    std::lock_guard lock(mutex);
    return !image.complete() || image.epoch() < expectedEpoch;
  }

  // Until the network thread has something to do with no socket or request to wake it: the first
  // reply that gives up, the idle repair, or a snapshot held back by its back-off.
  std::chrono::milliseconds pollTimeout() {
    const auto now = Clock::now();
    double ms = kMaxPollMs;
    for (const auto& [id, p] : awaiting) ms = std::min(ms, givesUpAfterMs(p) - msBetween(p.sent, now));
    if (!fetching) {
      if (behind()) ms = std::min(ms, idleRepairAfterMs() - msBetween(lastTiles, now));
      if (needSnapshot && !snapshotPending) ms = std::min(ms, msBetween(now, nextSnapshotAt));
    }
    // At least 1 ms: the checks compare with `>` and `<`, so a deadline is past only after it.
    return std::chrono::milliseconds(std::max(1L, long(std::ceil(ms))));
  }

  void run() {
    // On the per-viewer path the first fetch asks for the frame as it is: the join's picture.
    if (options.snapshotOnJoin && !fetching) askSnapshot();
    else lastTiles = Clock::now();  // the idle repair waits as after a tile message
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
      zmq::pollitem_t items[] = {{sub.handle(), 0, ZMQ_POLLIN, 0},
                                 {dealer.handle(), 0, ZMQ_POLLIN, 0},
                                 {nullptr, wake.fd[0], ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 3, pollTimeout());
      } catch (const zmq::error_t& e) {
        if (e.num() != EINTR) throw;
        continue;  // interrupted by a signal: poll again
      }
      // Drained before the outbox is read at the top of the loop: a request queued after this
      // finds its wake still in the pipe.
      if (items[2].revents & ZMQ_POLLIN) wake.drain();
      if (items[0].revents & ZMQ_POLLIN) {
        zmq::message_t raw;
        for (int n = 0; n < kStreamMessagesPerTurn && sub.recv(raw, zmq::recv_flags::dontwait); ++n) onStream(raw);
      }
      // The control socket is read every turn, whether or not the poll saw it: the stream may
      // have kept the poll busy.
      std::vector<zmq::message_t> frames;
      while (zmq::recv_multipart(dealer, std::back_inserter(frames), zmq::recv_flags::dontwait)) {
        onReply(frames);
        frames.clear();
      }
      expireReplies();
      if (fetching) {
        // A record that did not fit: the server sends the frame again from the start.
        if (needSnapshot) fetchRestart = true;
        needSnapshot = false;
        pumpFetches();
        continue;
      }
      if (behind() && msBetween(lastTiles, Clock::now()) > idleRepairAfterMs()) {
        needSnapshot = true;
        lastTiles = Clock::now();
      }
      if (needSnapshot) askSnapshot();
    }
  }
};

Subscriber::Subscriber(SubscriberOptions options) : m_impl(std::make_unique<Impl>(std::move(options))) {}
Subscriber::~Subscriber() = default;

std::string Subscriber::request(const std::string& body, double timeoutMs,
                                const std::function<void(double waitedMs)>& waiting) {
  auto promise = std::make_shared<std::promise<std::string>>();
  auto future = promise->get_future();
  {
    std::lock_guard lock(m_impl->mutex);
    json parsed = json::parse(body, nullptr, false);
    if (!parsed.is_object()) throw std::invalid_argument("subscriber: a request must be a JSON object: " + body);
    Pending p{std::move(parsed), Pending::Kind::User, promise};
    p.timeoutMs = timeoutMs + 1000;  // kept for its reply as long as the caller waits for it
    m_impl->outbox.push_back(std::move(p));
  }
  m_impl->wake.wake();
  const auto start = Clock::now();
  for (;;) {
    const double waited = msBetween(start, Clock::now());
    if (waited >= timeoutMs) throw std::runtime_error("subscriber: no reply to " + body);
    const double slice = waiting ? std::min(1000.0, timeoutMs - waited) : timeoutMs - waited;
    if (future.wait_for(std::chrono::duration<double, std::milli>(slice)) == std::future_status::ready) break;
    if (waiting && msBetween(start, Clock::now()) < timeoutMs) waiting(msBetween(start, Clock::now()));
  }
  return future.get();
}

std::uint64_t Subscriber::setCamera(double az, double el, double zoom) {
  std::string reply = request(json({{"type", "set_camera"}, {"azimuth", az}, {"elevation", el}, {"zoom", zoom}}).dump());
  json r = json::parse(reply, nullptr, false);
  if (!r.is_object() || r.value("type", "") != "ok" || !r.contains("epoch") || !r["epoch"].is_number_unsigned())
    throw std::runtime_error("subscriber: set_camera failed: " + reply);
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
