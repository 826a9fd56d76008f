// The render server end to end over loopback: several viewers, late joiners, camera changes
// mid-frame, forced drops repaired by snapshots, and hostile control messages.
#include <catch2/catch.hpp>

#include <future>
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
using test::reference;
using test::smallFrames;

std::shared_ptr<const Volume> phantom() { return test::phantom48(); }

SubscriberOptions viewer(const std::string& endpoint) {
  SubscriberOptions s;
  s.controlEndpoint = endpoint;
  return s;
}

}  // namespace

TEST_CASE("four viewers and a late joiner end with the image tilecast render makes", "[transport][server]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  std::vector<std::unique_ptr<Subscriber>> viewers;
  for (int i = 0; i < 4; ++i) viewers.push_back(std::make_unique<Subscriber>(viewer(rs.endpoint())));
  const std::uint64_t epoch = viewers[0]->setCamera(30, 10, 1.2);
  const auto expected = reference(phantom(), o, 30, 10, 1.2);
  for (auto& v : viewers) {
    REQUIRE(v->waitForComplete(epoch, 20000));
    ProgressiveImage img = v->image();
    CHECK(img.epoch() == epoch);
    CHECK(img.rgba8() == expected);
  }
  Subscriber late(viewer(rs.endpoint()));
  REQUIRE(late.waitForComplete(epoch, 20000));
  CHECK(late.image().rgba8() == expected);
  CHECK(late.stats().snapshots >= 1);
}

TEST_CASE("a served frame of a CT with a dose equals the offline render, through dose parameter changes",
          "[transport][server][fusion]") {
  // The dose: the phantom's own values seen as Gy on a grid shifted by a fraction of a voxel.
  Volume dose = *phantom();
  dose.grid().originMm = dose.grid().originMm + Vec3{1.3, -0.7, 2.1};
  Scene scene = Scene::single(phantom(), defaultTransferFunction(*phantom()), "ct");
  scene.add({"dose", FieldKind::Dose, std::make_shared<const Volume>(std::move(dose)), {}});
  ServerOptions o = smallFrames();
  o.initial.settings.dose.prescriptionGy = 30;
  o.initial.settings.dose.opacityPerMm = 1;
  RunningServer rs(o, scene);
  Subscriber v(viewer(rs.endpoint()));
  std::uint64_t epoch = v.setCamera(30, 10, 1.2);
  REQUIRE(v.waitForComplete(epoch, 20000));
  RenderSettings s = o.initial.settings;
  CHECK(v.image().rgba8() == reference(scene, s, o, 30, 10, 1.2));
  CHECK(v.image().rgba8() != reference(Scene::single(phantom(), defaultTransferFunction(*phantom())), s, o, 30, 10, 1.2));
  // A viewer learns of the dose from the histogram reply's fields (its dose bar needs one).
  const json fields = json::parse(v.request(R"({"type": "histogram"})", 5000))["fields"];
  REQUIRE(fields.size() == 2);
  CHECK(fields[0]["name"] == "ct");
  CHECK(fields[1]["kind"] == "dose");
  const json reply = json::parse(
      v.request(R"({"type": "set_params", "doseStyle": "colormap", "doseFloor": 20, "prescription": 40})", 5000));
  REQUIRE(reply["type"] == "ok");
  epoch = reply["epoch"].get<std::uint64_t>();
  REQUIRE(v.waitForComplete(epoch, 20000));
  s.dose.style = DoseRendering::Style::Colormap;
  s.dose.floorPercent = 20;
  s.dose.prescriptionGy = 40;
  CHECK(v.image().rgba8() == reference(scene, s, o, 30, 10, 1.2));
  // A dose parameter that means nothing here, and a mode that cannot draw the dose, are refused.
  CHECK_THAT(v.request(R"({"type": "set_params", "doseFloor": 5, "doseStyle": "isodose"})", 5000),
             Catch::Contains("doseFloor"));
  CHECK_THAT(v.request(R"({"type": "set_params", "mode": "mip"})", 5000), Catch::Contains("'dose'"));
}

TEST_CASE("a crop box and clip planes set over the wire cut the served frame as they cut the offline one",
          "[transport][server][clip]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  Subscriber v(viewer(rs.endpoint()));
  const Vec3 c = phantom()->grid().centreMm();
  const json request = {{"type", "set_params"},
                        {"crop", {c.x - 20, c.x + 20, c.y - 30, c.y + 5, c.z - 30, c.z + 30}},
                        {"clip", {{1, 0, 1, c.x + c.z - 3}}}};
  json reply = json::parse(v.request(request.dump(), 5000));
  REQUIRE(reply["type"] == "ok");
  std::uint64_t epoch = v.setCamera(30, 10, 1.2);
  REQUIRE(v.waitForComplete(epoch, 20000));
  RenderSettings s = o.initial.settings;
  s.cropped = true;
  s.crop = {{c.x - 20, c.y - 30, c.z - 30}, {c.x + 20, c.y + 5, c.z + 30}};
  s.clipPlanes = {{{1, 0, 1}, c.x + c.z - 3}};
  const Scene scene = Scene::single(phantom(), defaultTransferFunction(*phantom()));
  CHECK(v.image().rgba8() == reference(scene, s, o, 30, 10, 1.2));
  CHECK(v.image().rgba8() != reference(phantom(), o, 30, 10, 1.2));
  // [] takes both away: the whole phantom again.
  reply = json::parse(v.request(R"({"type": "set_params", "crop": [], "clip": []})", 5000));
  REQUIRE(reply["type"] == "ok");
  epoch = reply["epoch"].get<std::uint64_t>();
  REQUIRE(v.waitForComplete(epoch, 20000));
  CHECK(v.image().rgba8() == reference(phantom(), o, 30, 10, 1.2));
  CHECK_THAT(v.request(R"({"type": "set_params", "clip": [[0, 0, 0, 1]]})", 5000), Catch::Contains("zero normal"));
}

TEST_CASE("a viewer that changes the camera at once is sent nothing of the old frame", "[transport][server]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  {
    Subscriber first(viewer(rs.endpoint()));  // the server's first frame, complete before the others join
    REQUIRE(first.waitForComplete(rs.server->stats().epoch, 20000));
  }
  const std::uint64_t old = rs.server->stats().epoch;
  for (bool onJoin : {true, false}) {
    SubscriberOptions so = viewer(rs.endpoint());
    so.snapshotOnJoin = onJoin;
    auto oldParts = std::make_shared<std::atomic<int>>(0);
    so.onMessage = [=](const Message& m, bool fromSnapshot, std::size_t) {
      if (fromSnapshot && m.header.epoch <= old) ++*oldParts;
    };
    Subscriber v(so);
    if (onJoin) REQUIRE(v.waitForComplete(old, 20000));  // the late joiner's picture comes by snapshot
    const std::uint64_t epoch = v.setCamera(onJoin ? 10 : 20, 5, 1.1);
    REQUIRE(v.waitForComplete(epoch, 20000));
    CHECK(v.image().rgba8() == reference(phantom(), o, onJoin ? 10 : 20, 5, 1.1));
    INFO("snapshotOnJoin " << onJoin);
    if (onJoin) CHECK(oldParts->load() > 0);
    else CHECK(oldParts->load() == 0);
  }
}

TEST_CASE("a zoomed-out frame's empty tiles arrive as fills, in the stream and in snapshots",
          "[transport][server][fill]") {
  ServerOptions o = smallFrames();
  {
    // The view has empty tiles: the same frame, rendered here.
    FrameParameters p = o.initial;
    p.view.azimuthDeg = 20;
    p.view.elevationDeg = 10;
    p.view.zoom = 0.4;
    FrameRequest r = makeFrameRequest(p, Scene::single(phantom()));
    Engine engine(Scene::single(phantom()), EngineOptions{1});
    RenderHandle h = engine.render(r, std::make_shared<ImageAssembler>(r.size, r.refinement));
    h.wait();
    REQUIRE(h.stats().emptyTiles > 0);
  }
  RunningServer rs(o);
  Subscriber v(viewer(rs.endpoint()));
  const std::uint64_t epoch = v.setCamera(20, 10, 0.4);
  const auto expected = reference(phantom(), o, 20, 10, 0.4);
  REQUIRE(v.waitForComplete(epoch, 20000));
  CHECK(v.image().rgba8() == expected);
  // A fill's raw size is its whole tile's, so every pixel of the frame is accounted for.
  CHECK(v.stats().frame.rawBytes >= std::uint64_t(o.initial.size.width) * o.initial.size.height * 4);
  Subscriber late(viewer(rs.endpoint()));
  REQUIRE(late.waitForComplete(epoch, 20000));
  CHECK(late.image().rgba8() == expected);
}

TEST_CASE("a camera change mid-frame leaves every viewer with the new frame and no stale tile",
          "[transport][server]") {
  ServerOptions o = smallFrames({256, 192});
  auto volume = std::make_shared<const Volume>(makeSheppLogan(96));
  TransferFunction glass = presetTransferFunction("ct-glass", volume->range(), guessHuOffset(*volume));
  RunningServer rs(o, volume, glass);  // ct-glass: no early termination, frames take a while
  Subscriber a(viewer(rs.endpoint())), b(viewer(rs.endpoint()));
  const std::uint64_t first = a.setCamera(0, 0, 1.3);
  // Change the camera once the first frame has started to arrive, not before.
  auto started = std::make_shared<std::promise<void>>();
  auto once = std::make_shared<std::atomic<bool>>(false);
  b.onUpdate([=](const ProgressiveImage& img) {
    if (img.epoch() == first && img.pixelsKnown() > 0 && !once->exchange(true)) started->set_value();
  });
  REQUIRE(started->get_future().wait_for(std::chrono::seconds(20)) == std::future_status::ready);
  const std::uint64_t second = b.setCamera(60, 20, 1.3);
  CHECK(second > first);
  const auto expected = reference(volume, o, 60, 20, 1.3, &glass);
  for (Subscriber* v : {&a, &b}) {
    REQUIRE(v->waitForComplete(second, 30000));
    CHECK(v->image().epoch() == second);
    CHECK(v->image().rgba8() == expected);
  }
}

TEST_CASE("dropped messages are detected and repaired by snapshots", "[transport][server][drops]") {
  ServerOptions o = smallFrames({256, 256});
  o.publisher.maxBatchBytes = 0;      // one message per tile-level or fill: up to 1024 for this frame
  o.publisher.sendHighWaterMark = 4;  // PUB drops as soon as a subscriber lags
  o.publisher.sendBufferBytes = 4096;
  RunningServer rs(o);
  // What lies between the server and a stalled viewer: 4 + 4 messages queued by ZeroMQ, the two
  // kernel buffers (Linux doubles what is asked for) and ZeroMQ's 8 KB batches at either end.
  const std::uint64_t inFlight = 2 * 4096 * 2 + 2 * 8192 + 8 * 1024;
  Subscriber fast(viewer(rs.endpoint()));
  SubscriberOptions so = viewer(rs.endpoint());
  so.receiveHighWaterMark = 4;
  so.receiveBufferBytes = 4096;
  // The slow viewer stalls on the new frame's first stream message until the fast viewer has the
  // whole frame, so the server has sent all of it while this viewer read nothing: it must drop.
  // Epochs after `before` stall; none until the slow viewer is known to be subscribed.
  auto before = std::make_shared<std::atomic<std::uint64_t>>(UINT64_MAX);
  std::promise<void> fastDone;
  std::shared_future<void> released = fastDone.get_future().share();
  auto stalled = std::make_shared<std::atomic<bool>>(false);
  so.onMessage = [=](const Message& m, bool fromSnapshot, std::size_t) {
    if (!fromSnapshot && m.header.epoch > before->load() && !stalled->exchange(true))
      released.wait_for(std::chrono::seconds(30));
  };
  Subscriber slow(so);
  // A subscription takes effect some time after the connection: frames until a stream message
  // has reached the slow viewer (bounded), so that the measured frame's messages are sent to it.
  for (int warm = 0; slow.stats().messages == 0; ++warm) {
    REQUIRE(warm < 20);
    const std::uint64_t e = fast.setCamera(10 + warm, 0, 1.1);
    REQUIRE(fast.waitForComplete(e, 30000));
    REQUIRE(slow.waitForComplete(e, 30000));
  }
  before->store(rs.server->stats().epoch);
  const std::uint64_t epoch = fast.setCamera(45, 30, 1.1);
  REQUIRE(fast.waitForComplete(epoch, 30000));
  // The frame is far larger than what can be in flight, so losing part of it is certain.
  INFO("frame bytes " << fast.stats().frame.bytes);
  REQUIRE(fast.stats().frame.bytes > 4 * inFlight);
  fastDone.set_value();
  REQUIRE(slow.waitForComplete(epoch, 30000));
  CHECK(stalled->load());
  CHECK(slow.stats().gaps > 0);
  CHECK(slow.stats().snapshots >= 1);
  const auto expected = reference(phantom(), o, 45, 30, 1.1);
  CHECK(slow.image().rgba8() == expected);
  CHECK(fast.image().rgba8() == expected);
}

TEST_CASE("malformed control messages get error replies and the server goes on", "[transport][server][malformed]") {
  ServerOptions o = smallFrames({48, 40});
  o.maxControlBytes = 4096;
  RunningServer rs(o);
  zmq::context_t ctx;
  zmq::socket_t raw(ctx, zmq::socket_type::dealer);
  raw.set(zmq::sockopt::linger, 0);
  raw.connect(rs.endpoint());
  auto ask = [&](const std::string& body) -> json {
    raw.send(zmq::buffer(body));
    zmq::pollitem_t items[] = {{raw.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(5000));
    REQUIRE((items[0].revents & ZMQ_POLLIN));
    std::vector<zmq::message_t> frames;
    REQUIRE(zmq::recv_multipart(raw, std::back_inserter(frames)));
    return json::parse(frames[0].to_string());
  };
  struct Case {
    const char* body;
    const char* mentions;
  };
  for (Case c : {Case{"not json", "JSON"}, Case{"[1, 2]", "type"}, Case{R"({"type": 5})", "type"},
                 Case{R"({"type": "launch"})", "launch"}, Case{R"({"type": "set_params", "width": -3})", "width"},
                 Case{R"({"type": "set_params", "mode": "hologram"})", "mode"},
                 Case{R"({"type": "set_params", "levels": 20})", "levels"},
                 Case{R"({"type": "set_params", "preintegrate": 1})", "preintegrate"},
                 Case{R"({"type": "set_params", "skip": "no"})", "skip"},
                 Case{R"({"type": "set_camera", "eye": [1, 2], "lookAt": [0, 0, 0]})", "eye"},
                 Case{R"({"type": "set_camera", "azimuth": "left"})", "azimuth"},
                 Case{R"({"type": "set_camera", "zoom": -1})", "zoom"},
                 Case{R"({"type": "set_transfer_function", "tf": "nope"})", "nope"},
                 Case{R"({"type": "set_transfer_function", "tf": {"colour": 1}})", "colour"}}) {
    json reply = ask(c.body);
    INFO(c.body << " -> " << reply.dump());
    CHECK(reply["type"] == "error");
    CHECK_THAT(reply["message"].get<std::string>(), Catch::Contains(c.mentions));
  }
  CHECK(ask(R"({"type": "set_params", "preintegrate": true, "skip": false})")["type"] == "ok");
  CHECK(ask(R"({"type": "set_params", "preintegrate": false, "skip": true})")["type"] == "ok");  // as before
  // Oversized: the server drops that connection (ZMQ_MAXMSGSIZE) and serves everyone else.
  zmq::socket_t big(ctx, zmq::socket_type::dealer);
  big.set(zmq::sockopt::linger, 0);
  big.connect(rs.endpoint());
  big.send(zmq::buffer(std::string(100000, 'x')));
  // A frame shape this protocol does not use: ignored.
  raw.send(zmq::buffer(std::string("a")), zmq::send_flags::sndmore);
  raw.send(zmq::buffer(std::string("b")), zmq::send_flags::sndmore);
  raw.send(zmq::buffer(std::string("c")));
  CHECK(ask(R"({"type": "hello"})")["type"] == "welcome");
  Subscriber v(viewer(rs.endpoint()));
  const std::uint64_t epoch = v.setCamera(10, 5, 1.2);
  REQUIRE(v.waitForComplete(epoch, 20000));
  CHECK(v.image().rgba8() == reference(phantom(), o, 10, 5, 1.2));
  CHECK(rs.server->stats().errors >= 12);
  CHECK(ask(R"({"type": "bye"})")["type"] == "bye");
}

TEST_CASE("bursts of camera updates are coalesced: the newest wins", "[transport][server]") {
  ServerOptions o = smallFrames({64, 64});
  RunningServer rs(o);
  Subscriber v(viewer(rs.endpoint()));
  std::vector<std::future<std::string>> replies;
  std::uint64_t last = 0;
  for (int i = 0; i < 20; ++i) last = std::max(last, v.setCamera(i * 3.0, 0, 1.2));
  REQUIRE(v.waitForComplete(last, 20000));
  CHECK(v.image().rgba8() == reference(phantom(), o, 57, 0, 1.2));
  CHECK(rs.server->stats().frames <= 21);
}

TEST_CASE("a subscriber rejects malformed tile messages and keeps following", "[transport][server][malformed]") {
  // A stand-in server: a ROUTER that welcomes and answers snapshots with nothing, and a PUB from
  // which the test sends garbage, a corrupted message and then a valid one-tile frame.
  zmq::context_t ctx;
  zmq::socket_t router(ctx, zmq::socket_type::router), pub(ctx, zmq::socket_type::pub);
  router.set(zmq::sockopt::linger, 0);
  pub.set(zmq::sockopt::linger, 0);
  router.bind("tcp://127.0.0.1:*");
  pub.bind("tcp://127.0.0.1:*");
  const std::string pubEndpoint = pub.get(zmq::sockopt::last_endpoint);
  std::atomic<bool> stop{false};
  std::thread control([&] {
    while (!stop.load()) {
      zmq::pollitem_t items[] = {{router.handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(10));
      if (!(items[0].revents & ZMQ_POLLIN)) continue;
      std::vector<zmq::message_t> frames;
      if (!zmq::recv_multipart(router, std::back_inserter(frames))) continue;
      json req = json::parse(frames.back().to_string());
      json reply = req["type"] == "hello"
                       ? json{{"type", "welcome"}, {"version", kVersion}, {"pub", pubEndpoint}, {"epoch", 1}}
                       : json{{"type", "snapshot"}, {"epoch", 0}, {"sequence", 0}, {"parts", 0}};
      if (req.contains("id")) reply["id"] = req["id"];
      router.send(frames[0], zmq::send_flags::sndmore);
      router.send(zmq::buffer(reply.dump()));
    }
  });
  SubscriberOptions so;
  so.controlEndpoint = router.get(zmq::sockopt::last_endpoint);
  Subscriber sub(so);

  // A 4 × 4 frame of one tile in one level.
  MessageBuilder b({PixelFormat::Rgba8, Codec::Lz4, 3});
  MessageHeader h;
  h.epoch = 1;
  h.sequence = 1;
  h.width = h.height = 4;
  h.refinement = {1, 4};
  b.begin(h);
  std::vector<std::uint8_t> pixels(16 * 4);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = std::uint8_t(i * 3);
  b.add(0, 0, 0, 16, pixels);
  const std::vector<std::uint8_t> good = b.finish(kFlagFrameComplete);
  std::vector<std::uint8_t> corrupted = good;
  corrupted[good.size() - 3] ^= 0x40;
  // The subscription takes a moment to reach the PUB: resend until the frame is complete.
  bool complete = false;
  for (int attempt = 0; attempt < 200 && !complete; ++attempt) {
    pub.send(zmq::buffer(std::string("garbage that is no tile message at all")));
    pub.send(zmq::buffer(corrupted));
    pub.send(zmq::buffer(good));
    complete = sub.waitForComplete(1, 25);
  }
  stop.store(true);
  control.join();
  REQUIRE(complete);
  CHECK(sub.image().rgba8() == pixels);
  CHECK(sub.stats().malformed >= 2);
}

TEST_CASE("servers closed just after their viewers leave the process's other sockets working",
          "[transport][server]") {
  // A viewer's disconnection reaches the server's control socket as a monitor event, sent by
  // ZeroMQ's I/O thread, which the transport's sockets share. Sent after the server's reading
  // end had closed, such an event used to stall that thread for good: every later socket of the
  // process went silent. The window is short, so the test opens it many times.
  for (int round = 0; round < 40; ++round) {
    RunningServer rs(smallFrames({16, 16}));
    auto v = std::make_unique<Subscriber>(viewer(rs.endpoint()));  // throws if no server answers
    v.reset();  // the viewer leaves, and the server closes at once after it
  }
  RunningServer last(smallFrames({16, 16}));
  Subscriber v(viewer(last.endpoint()));
  const std::uint64_t epoch = v.setCamera(30, 20, 1.0);
  CHECK(v.waitForComplete(epoch, 30000));
}
