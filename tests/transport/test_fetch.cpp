// The per-viewer path (docs/PROTOCOL.md, "fetch"): a viewer that fetches ends with the image
// `tilecast render` makes; replies go coarse first, keep to their credit and carry nothing of a
// superseded frame; a waiting fetch is answered as soon as the new frame's tiles come; a restart
// sends the frame again; bad fields are refused by name; Auto moves a fast viewer to the stream.
#include <catch2/catch.hpp>

#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"

#include "loopback_server.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using nlohmann::json;

namespace {

using test::RunningServer;
using test::smallFrames;

std::vector<std::uint8_t> reference(const ServerOptions& o, double az, double el, double zoom) {
  return test::reference(test::phantom48(), o, az, el, zoom);
}

SubscriberOptions viewer(const std::string& endpoint, Delivery delivery) {
  SubscriberOptions s;
  s.controlEndpoint = endpoint;
  s.delivery = delivery;
  return s;
}

// A raw DEALER speaking the protocol by hand; replies come as their frames.
class RawClient {
 public:
  explicit RawClient(const std::string& endpoint) {
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(endpoint);
  }
  void send(const json& body) { socket.send(zmq::buffer(body.dump())); }
  // The next reply, or nothing within timeoutMs.
  std::vector<zmq::message_t> next(int timeoutMs = 20000) {
    std::vector<zmq::message_t> frames;
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(timeoutMs));
    if (items[0].revents & ZMQ_POLLIN) (void)zmq::recv_multipart(socket, std::back_inserter(frames));
    return frames;
  }
  json ask(const json& body) {
    send(body);
    auto frames = next();
    REQUIRE(!frames.empty());
    return json::parse(frames[0].to_string());
  }
  zmq::context_t ctx;
  zmq::socket_t socket{ctx, zmq::socket_type::dealer};
};

struct FetchReply {
  json head;
  std::vector<Message> parts;
  std::size_t bytes = 0;
};

FetchReply decodeReply(std::vector<zmq::message_t>& frames) {
  REQUIRE(!frames.empty());
  FetchReply r;
  r.head = json::parse(frames[0].to_string());
  for (std::size_t i = 1; i < frames.size(); ++i) {
    r.parts.push_back(decodeMessage({static_cast<const std::uint8_t*>(frames[i].data()), frames[i].size()}));
    r.bytes += frames[i].size();
  }
  return r;
}

// Waits (bounded) until the server has published every tile-level of its frame `epoch` (0: its
// first frame) and returns the server's epoch then.
std::uint64_t waitForServerFrame(const RunningServer& rs, std::uint64_t epoch = 0) {
  Subscriber watcher(viewer(rs.endpoint(), Delivery::Stream));
  REQUIRE(watcher.waitForComplete(std::max<std::uint64_t>(epoch, 1), 20000));
  return rs.server->stats().epoch;
}

}  // namespace

TEST_CASE("viewers on the per-viewer path end with the image tilecast render makes", "[transport][fetch]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  Subscriber a(viewer(rs.endpoint(), Delivery::Fetch)), b(viewer(rs.endpoint(), Delivery::Fetch));
  for (double az : {30.0, 75.0}) {
    const std::uint64_t epoch = a.setCamera(az, 10, 1.2);
    const auto expected = reference(o, az, 10, 1.2);
    for (Subscriber* v : {&a, &b}) {
      REQUIRE(v->waitForComplete(epoch, 20000));
      CHECK(v->image().rgba8() == expected);
      const SubscriberStats st = v->stats();
      CHECK(st.fetching);
      CHECK(st.fetches > 0);
      CHECK(st.snapshots == 0);  // the stream is not followed, so nothing needs repair
      CHECK(st.malformed == 0);
    }
  }
  // A late joiner's picture comes by fetch too.
  const std::uint64_t now = rs.server->stats().epoch;
  Subscriber late(viewer(rs.endpoint(), Delivery::Fetch));
  REQUIRE(late.waitForComplete(now, 20000));
  CHECK(late.image().rgba8() == reference(o, 75, 10, 1.2));
  CHECK(late.stats().snapshots == 0);
}

TEST_CASE("fetch replies go coarse first, keep to their credit and never carry a superseded frame",
          "[transport][fetch]") {
  ServerOptions o = smallFrames({128, 96});
  RunningServer rs(o);
  RawClient c(rs.endpoint());
  REQUIRE(c.ask({{"type", "hello"}, {"version", kVersion}})["type"] == "welcome");
  const json ok = c.ask({{"type", "set_camera"}, {"azimuth", 40}, {"elevation", 15}});
  REQUIRE(ok["type"] == "ok");
  const std::uint64_t epoch = ok["epoch"];
  waitForServerFrame(rs, epoch);

  // The whole frame, 1500 bytes at a time: levels never go back, each reply is within its credit
  // but for its last record, and together they make the frame.
  const std::size_t credit = 1500;
  ProgressiveImage image(epoch, o.initial.size.width, o.initial.size.height, o.initial.refinement);
  int lastLevel = 0, replies = 0;
  bool complete = false;
  while (!complete) {
    REQUIRE(++replies < 10000);
    c.send({{"type", "fetch"}, {"credit", credit}});
    auto frames = c.next();
    FetchReply r = decodeReply(frames);
    REQUIRE(r.head["type"] == "tiles");
    REQUIRE(r.head["epoch"] == epoch);
    CHECK(r.head["bytes"] == r.bytes);
    REQUIRE(!r.parts.empty());  // the frame is published whole: something is always lacking
    std::size_t lastRecord = 0;
    for (const Message& m : r.parts) {
      CHECK(m.header.type == MessageType::Fetched);
      CHECK(m.header.epoch == epoch);
      for (const TileRecord& rec : m.records) {
        const int level = rec.fill() ? 0 : rec.level;
        CHECK(level >= lastLevel);
        lastLevel = level;
        image.apply(rec);
        // At most its LZ4 bound (or stored raw, which is smaller).
        lastRecord = kRecordHeaderBytes + rec.rawSize() + rec.rawSize() / 255 + 16;
      }
    }
    // The reply stopped at the first record that reached the credit.
    CHECK(r.bytes < credit + lastRecord);
    complete = r.head["complete"];
    CHECK(complete == image.complete());
  }
  CHECK(replies > 3);
  CHECK(lastLevel == o.initial.refinement.levels - 1);
  CHECK(image.rgba8() == reference(o, 40, 15, 1.3));

  // Everything sent: a fetch that may not wait gets an empty reply at once.
  FetchReply empty = [&] {
    c.send({{"type", "fetch"}});
    auto f = c.next();
    return decodeReply(f);
  }();
  CHECK(empty.parts.empty());
  CHECK(empty.head["complete"] == true);

  // A new frame: fetches carry only it, from level 0.
  const json ok2 = c.ask({{"type", "set_camera"}, {"azimuth", 100}});
  const std::uint64_t epoch2 = ok2["epoch"];
  REQUIRE(epoch2 > epoch);
  waitForServerFrame(rs, epoch2);
  c.send({{"type", "fetch"}, {"credit", 4096}});
  auto frames = c.next();
  FetchReply r = decodeReply(frames);
  REQUIRE(r.head["epoch"] == epoch2);
  REQUIRE(!r.parts.empty());
  for (const Message& m : r.parts) {
    CHECK(m.header.epoch == epoch2);
    for (const TileRecord& rec : m.records) CHECK(rec.level == 0);
  }
}

TEST_CASE("a waiting fetch is answered when the new frame's tiles come; replies may overtake it",
          "[transport][fetch]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  RawClient c(rs.endpoint());
  REQUIRE(c.ask({{"type", "hello"}})["type"] == "welcome");
  waitForServerFrame(rs);
  // Take all of the current frame.
  for (int n = 0;; ++n) {
    REQUIRE(n < 1000);
    c.send({{"type", "fetch"}, {"credit", 1 << 20}});
    auto f = c.next();
    if (decodeReply(f).head["complete"] == true) break;
  }
  c.send({{"type", "fetch"}, {"credit", 1 << 20}, {"waitMs", 10000}, {"id", "waiting"}});
  c.send({{"type", "set_camera"}, {"azimuth", 50}, {"id", "camera"}});
  auto okFrames = c.next();
  REQUIRE(!okFrames.empty());
  const json ok = json::parse(okFrames[0].to_string());
  CHECK(ok["id"] == "camera");  // the waiting fetch did not hold the camera's reply back
  REQUIRE(ok["type"] == "ok");
  auto f = c.next();
  FetchReply r = decodeReply(f);
  CHECK(r.head["id"] == "waiting");
  CHECK(r.head["epoch"] == ok["epoch"]);
  CHECK(!r.parts.empty());
  CHECK(r.head["waitedMs"].get<double>() < 10000);
}

TEST_CASE("a fetching viewer that changes the camera at once is sent nothing of the old frame", "[transport][fetch]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  const std::uint64_t old = waitForServerFrame(rs);
  for (bool onJoin : {true, false}) {
    SubscriberOptions so = viewer(rs.endpoint(), Delivery::Fetch);
    so.snapshotOnJoin = onJoin;  // false: the first fetch skips the frame on the server now
    auto oldMessages = std::make_shared<std::atomic<int>>(0);
    so.onMessage = [=](const Message& m, bool, std::size_t) {
      if (m.header.epoch <= old) ++*oldMessages;
    };
    Subscriber v(so);
    if (onJoin) REQUIRE(v.waitForComplete(old, 20000));  // the join's picture, fetched
    const std::uint64_t epoch = v.setCamera(onJoin ? 15 : 25, 5, 1.1);
    REQUIRE(v.waitForComplete(epoch, 20000));
    CHECK(v.image().rgba8() == reference(o, onJoin ? 15 : 25, 5, 1.1));
    INFO("snapshotOnJoin " << onJoin);
    if (onJoin) CHECK(oldMessages->load() > 0);
    else CHECK(oldMessages->load() == 0);
  }
}

TEST_CASE("a fetch restart sends the frame again from level 0", "[transport][fetch]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  RawClient c(rs.endpoint());
  REQUIRE(c.ask({{"type", "hello"}})["type"] == "welcome");
  const std::uint64_t epoch = rs.server->stats().epoch;
  waitForServerFrame(rs, epoch);
  auto all = [&](bool restart) {
    std::vector<std::array<int, 3>> got;  // tile x, tile y, level
    for (int n = 0;; ++n) {
      REQUIRE(n < 1000);
      json req = {{"type", "fetch"}, {"credit", 8192}};
      if (restart && n == 0) req["restart"] = true;
      c.send(req);
      auto f = c.next();
      FetchReply r = decodeReply(f);
      for (const Message& m : r.parts)
        for (const TileRecord& rec : m.records) got.push_back({rec.tileX, rec.tileY, rec.level});
      if (r.head["complete"] == true) return got;
    }
  };
  const auto once = all(false);
  CHECK(!once.empty());
  CHECK(all(true) == once);
}

TEST_CASE("once a streaming viewer has a frame, one fetch returns all of it", "[transport][fetch]") {
  // The store takes a message's records before the message goes out: a fetch that follows a
  // streaming viewer's last message finds them. The window this closes is short, so many frames.
  ServerOptions o = smallFrames({64, 48});
  RunningServer rs(o);
  Subscriber watcher(viewer(rs.endpoint(), Delivery::Stream));
  RawClient c(rs.endpoint());
  REQUIRE(c.ask({{"type", "hello"}})["type"] == "welcome");
  for (int k = 0; k < 40; ++k) {
    const std::uint64_t epoch = watcher.setCamera(10.0 + 7 * k, 5, 1.1);
    REQUIRE(watcher.waitForComplete(epoch, 20000));
    c.send({{"type", "fetch"}, {"credit", 1 << 24}});
    auto f = c.next();
    const FetchReply r = decodeReply(f);
    INFO("frame " << k << ", epoch " << epoch);
    REQUIRE(r.head["epoch"] == epoch);
    CHECK(r.head["complete"] == true);
  }
}

TEST_CASE("fetch and probe fields out of range or of the wrong type are refused by name", "[transport][fetch][malformed]") {
  ServerOptions o = smallFrames({32, 32});
  RunningServer rs(o);
  RawClient c(rs.endpoint());
  struct Case {
    json request;
    std::string field;
  };
  const std::vector<Case> cases = {
      {{{"type", "fetch"}, {"credit", 10}}, "credit"},
      {{{"type", "fetch"}, {"credit", 1e12}}, "credit"},
      {{{"type", "fetch"}, {"credit", "lots"}}, "credit"},
      {{{"type", "fetch"}, {"credit", 4096.5}}, "credit"},
      {{{"type", "fetch"}, {"waitMs", -1}}, "waitMs"},
      {{{"type", "fetch"}, {"waitMs", 1e9}}, "waitMs"},
      {{{"type", "fetch"}, {"waitMs", nullptr}}, "waitMs"},
      {{{"type", "fetch"}, {"restart", "yes"}}, "restart"},
      {{{"type", "fetch"}, {"have", 3}}, "have"},
      {{{"type", "fetch"}, {"skip", "old"}}, "skip"},
      {{{"type", "fetch"}, {"skip", -2}}, "skip"},
      {{{"type", "probe"}, {"bytes", -1}}, "bytes"},
      {{{"type", "probe"}, {"bytes", 1 << 30}}, "bytes"},
      {{{"type", "probe"}, {"bytes", 2.5}}, "bytes"},
      {{{"type", "probe"}, {"padding", 1}}, "padding"},
  };
  for (const Case& k : cases) {
    const json reply = c.ask(k.request);
    INFO(k.request.dump() << " -> " << reply.dump());
    CHECK(reply["type"] == "error");
    CHECK(reply["message"].get<std::string>().rfind(k.field + ":", 0) == 0);
  }
  CHECK(c.ask({{"type", "hello"}})["type"] == "welcome");  // and the server serves on
  // A client of the previous version is told both versions at the handshake.
  const json old = c.ask({{"type", "hello"}, {"version", kVersion - 1}});
  CHECK(old["type"] == "error");
  CHECK_THAT(old["message"].get<std::string>(),
             Catch::Contains("protocol version " + std::to_string(kVersion)) && Catch::Contains(std::to_string(kVersion - 1)));
  // A probe's padding is as long as asked for: what a client times to estimate its link.
  const json probe = c.ask({{"type", "probe"}, {"bytes", 5000}});
  CHECK(probe["type"] == "probe");
  CHECK(probe["padding"].get<std::string>().size() == 5000);
}

TEST_CASE("Auto moves a viewer whose link is fast to the stream after one fetched frame", "[transport][fetch]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  SubscriberOptions so = viewer(rs.endpoint(), Delivery::Auto);
  so.probeLink = false;              // starts on fetch
  so.streamAboveBytesPerSecond = 1;  // any measured rate is fast enough: the switch itself is tested
  Subscriber v(so);
  const std::uint64_t first = v.setCamera(20, 0, 1.2);
  REQUIRE(v.waitForComplete(first, 20000));
  CHECK(v.image().rgba8() == reference(o, 20, 0, 1.2));
  CHECK(v.stats().linkBytesPerSecond > 0);
  // The switch follows the reply that completed the frame, on the network thread: the next
  // frames come by the stream whatever the order.
  for (double az : {60.0, 80.0}) {
    const std::uint64_t epoch = v.setCamera(az, 0, 1.2);
    REQUIRE(v.waitForComplete(epoch, 20000));
    CHECK(v.image().rgba8() == reference(o, az, 0, 1.2));
  }
  const SubscriberStats st = v.stats();
  CHECK_FALSE(st.fetching);
  CHECK(st.switches == 1);

  // One whose probe finds loopback faster than 1 MB/s starts on the stream: no fetch at all.
  SubscriberOptions probed = viewer(rs.endpoint(), Delivery::Auto);
  probed.streamAboveBytesPerSecond = 1e6;
  Subscriber p(probed);
  CHECK_FALSE(p.stats().fetching);
  CHECK(p.stats().linkBytesPerSecond >= 1e6);
  const std::uint64_t pe = p.setCamera(40, 0, 1.2);
  REQUIRE(p.waitForComplete(pe, 20000));
  CHECK(p.image().rgba8() == reference(o, 40, 0, 1.2));
  CHECK(p.stats().fetches == 0);

  // And one whose link is never fast enough (the probe's or the fetches') stays on the per-viewer path.
  SubscriberOptions slow = viewer(rs.endpoint(), Delivery::Auto);
  slow.streamAboveBytesPerSecond = 1e300;
  Subscriber s(slow);
  const std::uint64_t epoch = s.setCamera(10, 0, 1.2);
  REQUIRE(s.waitForComplete(epoch, 20000));
  CHECK(s.stats().fetching);
  CHECK(s.stats().switches == 0);
}
