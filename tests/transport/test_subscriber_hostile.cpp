// A viewer against a hostile server: messages that disagree with their frame, frames announced
// but never sent, floods while a snapshot is pending, and snapshots that never repair anything
// (findings 2 to 5 of issue 12). The stand-in server is a ROUTER and a PUB on loopback.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/progressive_image.hpp"
#include "tilecast/transport/subscriber.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// A message of one frame: `records` are (tile x, tile y, level) of a frame of `w` × `h` in
// `refinement`, each with the pixels its lattice has, all of value `value`.
std::vector<std::uint8_t> tileMessage(std::uint64_t epoch, std::uint64_t sequence, int w, int h, Refinement refinement,
                                      const std::vector<std::array<int, 3>>& records, std::uint8_t value = 7,
                                      MessageType type = MessageType::Tiles, std::uint8_t flags = 0) {
  MessageBuilder b({PixelFormat::Rgba8, Codec::None, 0});
  MessageHeader header;
  header.type = type;
  header.epoch = epoch;
  header.sequence = sequence;
  header.width = std::uint16_t(w);
  header.height = std::uint16_t(h);
  header.refinement = refinement;
  b.begin(header);
  const TileGrid grid(w, h, refinement.tileSize);
  for (auto [tx, ty, level] : records) {
    const TileRect t = grid.tile(tx, ty);
    const int n = refinement.newPixels(t.width, t.height, level);
    std::vector<std::uint8_t> px(std::size_t(n) * 4, value);
    b.add(std::uint16_t(tx), std::uint16_t(ty), std::uint8_t(level), std::uint32_t(n), px);
  }
  return b.finish(flags);
}

// A ROUTER that welcomes (announcing epoch 1) and answers snapshot requests with `snapshot`
// (nothing: never answered), and a PUB the test sends from. Counts the snapshot requests.
class FakeServer {
 public:
  using SnapshotReply = std::function<std::vector<std::string>(std::uint64_t count)>;
  explicit FakeServer(SnapshotReply snapshot) : m_snapshot(std::move(snapshot)) {
    for (zmq::socket_t* s : {&router, &pub}) {
      s->set(zmq::sockopt::linger, 0);
      s->bind("tcp://127.0.0.1:*");
    }
    pub.set(zmq::sockopt::sndhwm, 100000);
    m_pubEndpoint = pub.get(zmq::sockopt::last_endpoint);
    m_thread = std::thread([this] { run(); });
  }
  ~FakeServer() {
    m_stop.store(true);
    m_thread.join();
  }
  std::string controlEndpoint() const { return router.get(zmq::sockopt::last_endpoint); }
  std::uint64_t snapshotRequests() const { return m_snapshots.load(); }
  void send(const std::vector<std::uint8_t>& message) {
    std::lock_guard lock(m_pubMutex);
    pub.send(zmq::buffer(message), zmq::send_flags::none);
  }

 private:
  void run() {
    while (!m_stop.load()) {
      zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(10));
      if (!(items[0].revents & ZMQ_POLLIN)) continue;
      std::vector<zmq::message_t> frames;
      if (!zmq::recv_multipart(router, std::back_inserter(frames), zmq::recv_flags::dontwait)) continue;
      const json req = json::parse(frames.back().to_string());
      std::vector<std::string> parts;
      if (req["type"] == "hello") {
        parts = {json{{"type", "welcome"}, {"version", kVersion}, {"pub", m_pubEndpoint}, {"epoch", 1}}.dump()};
      } else if (req["type"] == "snapshot") {
        parts = m_snapshot(++m_snapshots);
      } else {
        parts = {json{{"type", "ok"}, {"epoch", 1}}.dump()};
      }
      if (parts.empty()) continue;
      json head = json::parse(parts[0]);
      if (req.contains("id")) head["id"] = req["id"];
      parts[0] = head.dump();
      router.send(frames[0], zmq::send_flags::sndmore);
      for (std::size_t i = 0; i < parts.size(); ++i)
        router.send(zmq::buffer(parts[i]), i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }

  zmq::context_t m_ctx;

 public:
  zmq::socket_t router{m_ctx, zmq::socket_type::router}, pub{m_ctx, zmq::socket_type::pub};

 private:
  SnapshotReply m_snapshot;
  std::string m_pubEndpoint;
  std::mutex m_pubMutex;
  std::atomic<bool> m_stop{false};
  std::atomic<std::uint64_t> m_snapshots{0};
  std::thread m_thread;
};

std::vector<std::string> emptySnapshot(std::uint64_t) {
  return {json{{"type", "snapshot"}, {"epoch", 0}, {"sequence", 0}, {"parts", 0}}.dump()};
}

std::string asText(const std::vector<std::uint8_t>& bytes) { return {bytes.begin(), bytes.end()}; }

// Waits until `done` holds, resending `message` (the subscription takes a moment to reach the
// PUB); false after `timeoutMs`.
bool sendUntil(FakeServer& server, const std::vector<std::uint8_t>& message, const std::function<bool()>& done,
               double timeoutMs = 10000) {
  const auto end = Clock::now() + std::chrono::milliseconds(long(timeoutMs));
  while (Clock::now() < end) {
    server.send(message);
    for (int i = 0; i < 5; ++i) {
      if (done()) return true;
      std::this_thread::yield();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // pace the resends
  }
  return done();
}

}  // namespace

TEST_CASE("a record that does not fit its frame is refused and changes nothing", "[transport][image][hostile]") {
  // Finding 2: a frame of one level in 16-pixel tiles; a record of level 1 (as a message of two
  // levels in 2-pixel tiles would carry) used to divide by a stride of 0.
  ProgressiveImage image(1, 16, 16, {1, 16});
  TileRecord level0;
  level0.pixelCount = 256;
  level0.pixels.assign(256 * 4, 9);
  image.apply(level0);
  REQUIRE(image.complete());
  const auto before = image.rgba8();
  TileRecord alien;
  alien.level = 1;
  alien.pixelCount = 3;
  alien.pixels.assign(12, 200);
  CHECK_THROWS_AS(image.apply(alien), DecodeError);
  TileRecord outside = level0;
  outside.tileX = 1;
  CHECK_THROWS_AS(image.apply(outside), DecodeError);
  TileRecord shortPayload = level0;
  shortPayload.pixels.resize(100);
  CHECK_THROWS_AS(image.apply(shortPayload), DecodeError);
  CHECK(image.rgba8() == before);
  CHECK(image.complete());
}

TEST_CASE("an announced frame allocates nothing large, and frames beyond the maximum are refused",
          "[transport][image][hostile][limits]") {
  // Finding 4: a 1 KB message announcing a 16384 x 16384 frame made the viewer allocate it.
  ProgressiveImage big(1, kMaxImageSide, kMaxImageSide, Refinement::fromLevels(5));
  CHECK(big.allocatedBytes() < (1u << 20));  // bookkeeping only; 256 MiB once every pixel has come
  TileRecord one;
  one.pixelCount = 1;
  one.pixels.assign(4, 1);
  big.apply(one);  // the first row of tiles: 8192 x 16 pixels
  CHECK(big.allocatedBytes() < (1u << 20) + std::size_t(kMaxImageSide) * 16 * 4);
  CHECK_THROWS_AS(ProgressiveImage(1, kMaxImageSide + 1, 16, Refinement::fromLevels(5)), std::invalid_argument);
  CHECK_THROWS_AS(ProgressiveImage(1, 16, 16, {3, 2}), std::invalid_argument);

  // Through a subscriber: six announcements of the largest frame, each with one record.
  FakeServer server(emptySnapshot);
  SubscriberOptions o;
  o.controlEndpoint = server.controlEndpoint();
  Subscriber sub(o);
  for (std::uint64_t e = 1; e <= 6; ++e) {
    const auto m = tileMessage(e, e, kMaxImageSide, kMaxImageSide, Refinement::fromLevels(5), {{0, 0, 0}});
    REQUIRE(sendUntil(server, m, [&] { return sub.image().epoch() >= e; }));
  }
  CHECK(sub.image().allocatedBytes() < (1u << 20) + std::size_t(kMaxImageSide) * 16 * 4);
}

TEST_CASE("a stream message of the frame in another geometry is rejected, and the viewer lives on",
          "[transport][subscriber][hostile]") {
  FakeServer server(emptySnapshot);
  SubscriberOptions o;
  o.controlEndpoint = server.controlEndpoint();
  Subscriber sub(o);
  const auto good = tileMessage(1, 1, 16, 16, {1, 16}, {{0, 0, 0}}, 9, MessageType::Tiles, kFlagFrameComplete);
  REQUIRE(sendUntil(server, good, [&] { return sub.waitForComplete(1, 0); }));
  const auto before = sub.image().rgba8();
  const auto alien = tileMessage(1, 2, 16, 16, {2, 2}, {{0, 0, 1}}, 200);
  const std::uint64_t malformed = sub.stats().malformed;
  REQUIRE(sendUntil(server, alien, [&] { return sub.stats().malformed > malformed; }));
  CHECK(sub.image().rgba8() == before);
  CHECK(sub.image().refinement() == Refinement{1, 16});
  // Still following: the next frame is shown.
  const auto next = tileMessage(2, 3, 16, 16, {1, 16}, {{0, 0, 0}}, 5, MessageType::Tiles, kFlagFrameComplete);
  REQUIRE(sendUntil(server, next, [&] { return sub.waitForComplete(2, 0); }));
  CHECK(sub.image().rgba8() == std::vector<std::uint8_t>(16 * 16 * 4, 5));
}

TEST_CASE("while a snapshot is pending, buffering is bounded and the control socket is still served",
          "[transport][subscriber][hostile]") {
  // Finding 3: the snapshot is never answered (it expires after 3 s); meanwhile the stream floods.
  FakeServer server([](std::uint64_t) { return std::vector<std::string>{}; });
  SubscriberOptions o;
  o.controlEndpoint = server.controlEndpoint();
  o.maxBufferedMessages = 64;
  o.maxBufferedBytes = 1u << 20;
  Subscriber sub(o);
  // The welcome announced epoch 1, which has not come: after 150 ms of silence a snapshot is asked for.
  const auto askedAt = Clock::now();
  while (server.snapshotRequests() == 0 && Clock::now() - askedAt < std::chrono::seconds(5))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(server.snapshotRequests() == 1);
  // 64 KiB of pixels per message, sent as fast as the PUB takes them, from another thread.
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> sent{0};
  std::thread flood([&] {
    std::vector<std::array<int, 3>> level0;
    for (int ty = 0; ty < 8; ++ty)
      for (int tx = 0; tx < 8; ++tx) level0.push_back({tx, ty, 0});
    std::uint64_t seq = 1;
    while (!stop.load()) {
      server.send(tileMessage(1, seq++, 128, 128, {1, 16}, level0));
      ++sent;
    }
  });
  // The flood ends however the checks below end (a request that times out throws).
  struct Joiner {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~Joiner() {
      stop.store(true);
      thread.join();
    }
  } joiner{stop, flood};
  // The control socket answers while the flood goes on.
  while (sub.stats().messages < 500 && sent.load() < 200000) std::this_thread::yield();
  const auto t0 = Clock::now();
  std::string reply;
  CHECK_NOTHROW(reply = sub.request(json{{"type", "set_camera"}, {"azimuth", 1}}.dump(), 5000));
  const double replyMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  REQUIRE_FALSE(reply.empty());
  CHECK(json::parse(reply)["type"] == "ok");
  INFO("reply after " << replyMs << " ms; " << sub.stats().messages << " stream messages received");
  CHECK(sub.stats().messages >= 500);
  CHECK(sub.stats().bufferOverflows >= 1);
  CHECK(sub.stats().maxBufferedBytes <= o.maxBufferedBytes);
}

TEST_CASE("snapshots that do not repair the frame are asked for again with backoff, not at once",
          "[transport][subscriber][hostile]") {
  // Finding 5: every snapshot holds a record of level 1 of a tile whose level 0 never came, so no
  // snapshot repairs anything; without backoff the viewer asked 25 000 times in 10 s.
  FakeServer server([](std::uint64_t) {
    const auto part = tileMessage(1, 1, 16, 16, Refinement::fromLevels(2), {{0, 0, 1}}, 3, MessageType::Snapshot, kFlagSnapshotEnd);
    return std::vector<std::string>{json{{"type", "snapshot"}, {"epoch", 1}, {"sequence", 1}, {"parts", 1}}.dump(),
                                    asText(part)};
  });
  SubscriberOptions o;
  o.controlEndpoint = server.controlEndpoint();
  o.snapshotBackoffMinMs = 25;
  o.snapshotBackoffMaxMs = 400;
  Subscriber sub(o);
  const auto start = Clock::now();
  while (server.snapshotRequests() < 3 && Clock::now() - start < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(server.snapshotRequests() >= 3);  // it keeps trying ...
  const std::uint64_t atThree = server.snapshotRequests();
  const auto t3 = Clock::now();
  // ... but, once the backoff has reached its cap, at most one request per 400 ms: in the next
  // 2 s at most 25 + 50 + ... + 400 ms waits (5 of them, 775 ms) and then one every 400 ms.
  while (Clock::now() - t3 < std::chrono::seconds(2)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::uint64_t inTwoSeconds = server.snapshotRequests() - atThree;
  INFO(inTwoSeconds << " snapshot requests in 2 s");
  CHECK(inTwoSeconds >= 2);
  CHECK(inTwoSeconds <= 10);
  CHECK(sub.stats().malformed >= atThree);
}

TEST_CASE("a message of the frame's epoch in another size is rejected though each of its records fits",
          "[transport][subscriber][hostile]") {
  // Finding 2, the check of the message against its frame on its own: the record-level checks
  // would pass this message (its tile (1, 0) is 16 × 16 in both sizes), so only the frame's
  // geometry can refuse it.
  FakeServer server(emptySnapshot);
  SubscriberOptions o;
  o.controlEndpoint = server.controlEndpoint();
  Subscriber sub(o);
  // 32 × 16 in one level of 16-pixel tiles: tile (0, 0) sent, tile (1, 0) still missing.
  const auto good = tileMessage(1, 1, 32, 16, {1, 16}, {{0, 0, 0}}, 9);
  REQUIRE(sendUntil(server, good, [&] { return sub.image().pixelsKnown() == 256; }));
  const auto before = sub.image().rgba8();
  const auto alien = tileMessage(1, 2, 48, 16, {1, 16}, {{1, 0, 0}}, 200);
  const std::uint64_t malformed = sub.stats().malformed;
  CHECK(sendUntil(server, alien, [&] { return sub.stats().malformed > malformed; }, 3000));
  CHECK(sub.image().rgba8() == before);
  CHECK_FALSE(sub.image().complete());
}
