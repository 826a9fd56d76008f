// The control requests the interactive viewer needs: the histogram (with what a viewer starts
// from) and set_params' tile size and lighting.
#include <catch2/catch.hpp>

#include <thread>

#include <nlohmann/json.hpp>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"

#include "loopback_server.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using nlohmann::json;

namespace {

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(40));
  return v;
}

// The shared loopback server, on this file's phantom.
struct RunningServer : test::RunningServer {
  explicit RunningServer(ServerOptions o) : test::RunningServer(std::move(o), phantom()) {}
};

ServerOptions smallFrames() {
  ServerOptions o;
  o.initial.size = {64, 48};
  o.initial.refinement = Refinement::fromLevels(3);
  o.threads = 2;
  return o;
}

json ask(Subscriber& s, const json& request) { return json::parse(s.request(request.dump())); }

SubscriberOptions viewer(const std::string& endpoint) {
  SubscriberOptions o;
  o.controlEndpoint = endpoint;
  return o;
}

}  // namespace

TEST_CASE("histogram: every voxel counted once, with the grid, transfer function and settings of the frame",
          "[transport][server][histogram]") {
  RunningServer rs(smallFrames());
  Subscriber s(viewer(rs.server->controlEndpoint()));
  const json h = ask(s, {{"type", "histogram"}, {"bins", 64}});
  REQUIRE(h["type"] == "histogram");
  REQUIRE(h["counts"].size() == 64);
  std::uint64_t total = 0;
  for (const json& c : h["counts"]) total += c.get<std::uint64_t>();
  CHECK(total == std::uint64_t(phantom()->grid().voxelCount()));
  CHECK(h["range"][0] == phantom()->range().lo);
  CHECK(h["range"][1] == phantom()->range().hi);
  CHECK(h["huOffset"] == guessHuOffset(*phantom()));
  CHECK(h["grid"]["dims"] == json({40, 40, 40}));
  CHECK(h["grid"]["patientSpace"] == phantom()->grid().hasPatientSpace);
  CHECK(h["tf"]["name"] == defaultTransferFunction(*phantom()).name);
  CHECK(h["params"]["mode"] == "composite");
  CHECK(h["params"]["light"].size() == 4);
  // The quality target, and the early termination chosen for it: NaN in RenderSettings, null here.
  CHECK(h["params"]["quality"] == RenderSettings{}.qualityDb);
  CHECK(h["params"]["ert"].is_null());
  // The same counts as the engine's histogram.
  const ValueHistogram direct = computeHistogram(*phantom(), 64);
  CHECK(h["counts"].get<std::vector<std::uint64_t>>() == direct.counts);
  // The current transfer function follows set_transfer_function.
  ask(s, {{"type", "set_transfer_function"}, {"tf", "ct-glass"}});
  CHECK(ask(s, {{"type", "histogram"}})["tf"]["name"] == "ct-glass");
  CHECK(ask(s, {{"type", "histogram"}})["counts"].size() == 256);
  // ... and so do set_params' quality and ert.
  ask(s, {{"type", "set_params"}, {"quality", 30}, {"ert", 0.95}});
  const json p = ask(s, {{"type", "histogram"}})["params"];
  CHECK(p["quality"] == 30.0);
  CHECK(p["ert"] == 0.95);
  // ... and step, under set_params' name for it.
  ask(s, {{"type", "set_params"}, {"step", 0.5}});
  CHECK(ask(s, {{"type", "histogram"}})["params"]["step"] == 0.5);
  // The scene's fields: here the one volume.
  const json fields = ask(s, {{"type", "histogram"}})["fields"];
  REQUIRE(fields.size() == 1);
  CHECK(fields[0]["kind"] == "scalar");
  CHECK(fields[0]["range"][1].get<double>() == phantom()->range().hi);
  // ... and crop and clip, in the forms set_params takes.
  CHECK(ask(s, {{"type", "histogram"}})["params"]["crop"] == json::array());
  const json crop = {-5, 5, -6, 6, -7, 7}, clip = {{0, 0, 1, 2.5}, {1, 1, 0, -3}};
  ask(s, {{"type", "set_params"}, {"crop", crop}, {"clip", clip}});
  CHECK(ask(s, {{"type", "histogram"}})["params"]["crop"] == crop);
  CHECK(ask(s, {{"type", "histogram"}})["params"]["clip"] == clip);
  // Hardened like every request: the field at fault first, unknown fields refused.
  const json bad = ask(s, {{"type", "histogram"}, {"bins", 0}});
  CHECK(bad["type"] == "error");
  CHECK_THAT(bad["message"].get<std::string>(), Catch::StartsWith("bins:"));
  const json unknown = ask(s, {{"type", "histogram"}, {"bin", 64}});
  CHECK(unknown["type"] == "error");
  CHECK_THAT(unknown["message"].get<std::string>(), Catch::StartsWith("bin:"));
  const json stats = ask(s, {{"type", "frame_stats"}, {"epoch", 1}});
  CHECK(stats["type"] == "error");
  CHECK_THAT(stats["message"].get<std::string>(), Catch::StartsWith("epoch:"));
}

TEST_CASE("set_params tile sets the tile size; with levels, tiles of several cells", "[transport][server][tile]") {
  RunningServer rs(smallFrames());
  Subscriber s(viewer(rs.server->controlEndpoint()));
  json ok = ask(s, {{"type", "set_params"}, {"tile", 8}});
  REQUIRE(ok["type"] == "ok");
  REQUIRE(s.waitForComplete(ok["epoch"], 20000));
  CHECK(s.image().refinement() == Refinement{4, 8});
  ok = ask(s, {{"type", "set_params"}, {"levels", 2}, {"tile", 16}});
  REQUIRE(ok["type"] == "ok");
  REQUIRE(s.waitForComplete(ok["epoch"], 20000));
  CHECK(s.image().refinement() == Refinement{2, 16});
  for (const json& bad : {json{{"type", "set_params"}, {"tile", 3}}, json{{"type", "set_params"}, {"tile", "big"}},
                          json{{"type", "set_params"}, {"levels", 4}, {"tile", 4}}}) {
    const json r = ask(s, bad);
    INFO(bad.dump() << " -> " << r.dump());
    CHECK(r["type"] == "error");
    CHECK_THAT(r["message"].get<std::string>(), Catch::Contains("tile"));
  }
}

TEST_CASE("frame_stats: the engine's numbers of the frame, with the sampling its quality target chose",
          "[transport][server][frame-stats]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  Subscriber s(viewer(rs.server->controlEndpoint()));
  const json ok = ask(s, {{"type", "set_params"}, {"quality", 30}});
  REQUIRE(ok["type"] == "ok");
  const std::uint64_t epoch = ok["epoch"];
  REQUIRE(s.waitForComplete(epoch, 20000));
  // The last tile can arrive just before the engine calls the frame done: ask until it has.
  json st;
  for (int i = 0; i < 10000; ++i) {
    st = ask(s, {{"type", "frame_stats"}});
    REQUIRE(st["type"] == "frame_stats");
    REQUIRE(st["epoch"] == epoch);
    if (st["done"] == true) break;
  }
  REQUIRE(st["done"] == true);
  CHECK(st["cancelled"] == false);
  CHECK(st["progress"] == 1.0);
  CHECK(st["renderMs"].get<double>() > 0);
  CHECK(st["level0Ms"].get<double>() <= st["renderMs"].get<double>());
  CHECK(st["setupMs"].get<double>() <= st["renderMs"].get<double>());
  CHECK(st["rays"].get<std::uint64_t>() > 0);
  // The step and early termination are the ones the engine chooses for this view at 30 dB.
  RenderSettings settings = o.initial.settings;
  settings.qualityDb = 30;
  const SamplingChoice c = chooseSampling(Scene::single(phantom(), defaultTransferFunction(*phantom())), settings,
                                          Camera::orbit(phantom()->grid(), o.initial.view.azimuthDeg, o.initial.view.elevationDeg,
                                                        o.initial.view.zoom),
                                          o.initial.size);
  CHECK(st["stepMm"] == c.stepMm);
  CHECK(st["ertAlpha"] == c.ertAlpha);
}

TEST_CASE("set_params light changes the shading as render's lighting does", "[transport][server][light]") {
  ServerOptions o = smallFrames();
  RunningServer rs(o);
  Subscriber s(viewer(rs.server->controlEndpoint()));
  const json ok = ask(s, {{"type", "set_params"}, {"light", {0.5, 0.3, 0.9, 8}}});
  REQUIRE(ok["type"] == "ok");
  REQUIRE(s.waitForComplete(ok["epoch"], 20000));
  RenderSettings lit = o.initial.settings;
  lit.lighting = {0.5, 0.3, 0.9, 8};
  const Image expected = render(Scene::single(phantom(), defaultTransferFunction(*phantom())),
                                Camera::orbit(phantom()->grid(), o.initial.view.azimuthDeg, o.initial.view.elevationDeg,
                                                        o.initial.view.zoom), lit, o.initial.size);
  TileLevel all;
  all.rgba = expected.rgba;
  all.pixelCount = expected.width * expected.height;
  CHECK(s.image().rgba8() == packPixels(all, PixelFormat::Rgba8));
  CHECK(ask(s, {{"type", "histogram"}})["params"]["light"] == json({0.5, 0.3, 0.9, 8.0}));
  for (const json& bad : {json{{"type", "set_params"}, {"light", {1, 2}}},
                          json{{"type", "set_params"}, {"light", {0.1, -1, 0, 1}}},
                          json{{"type", "set_params"}, {"light", {0.1, "a", 0, 1}}}}) {
    const json r = ask(s, bad);
    CHECK(r["type"] == "error");
    CHECK_THAT(r["message"].get<std::string>(), Catch::Contains("light"));
  }
}
