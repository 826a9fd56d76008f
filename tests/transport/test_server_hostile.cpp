// The render server against hostile and careless clients: every field of every request with
// wrong types, null, ±huge values and deep nesting gets an error naming it, and the server serves
// on (finding 1 of issue 12: one set_camera with "ortho": "yes" ended it for every viewer). Also
// the endpoint rules: no open port without CURVE or --insecure, and a tile endpoint viewers can use
// (finding 9).
#include <catch2/catch.hpp>

#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using nlohmann::json;

namespace {

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(32));
  return v;
}

ServerOptions smallFrames() {
  ServerOptions o;
  o.controlEndpoint = "tcp://127.0.0.1:*";
  o.initial.size = {48, 40};
  o.initial.refinement = Refinement::fromLevels(3);
  o.threads = 2;
  return o;
}

class RunningServer {
 public:
  explicit RunningServer(ServerOptions o) : server(Scene::single(phantom()), std::move(o)) {
    thread = std::thread([this] { server.run(); });
  }
  ~RunningServer() {
    server.stop();
    thread.join();
  }
  Server server;
  std::thread thread;
};

// A raw DEALER that sends one request and waits for its reply.
class RawClient {
 public:
  explicit RawClient(const std::string& endpoint) {
    socket.set(zmq::sockopt::linger, 0);
    socket.connect(endpoint);
  }
  json ask(const std::string& body) {
    socket.send(zmq::buffer(body));
    zmq::pollitem_t items[] = {{socket.handle(), 0, ZMQ_POLLIN, 0}};
    zmq::poll(items, 1, std::chrono::milliseconds(10000));
    REQUIRE((items[0].revents & ZMQ_POLLIN));
    std::vector<zmq::message_t> frames;
    REQUIRE(zmq::recv_multipart(socket, std::back_inserter(frames)));
    return json::parse(frames[0].to_string());
  }
  zmq::context_t ctx;
  zmq::socket_t socket{ctx, zmq::socket_type::dealer};
};

std::string nested(int depth) { return std::string(std::size_t(depth), '[') + "1" + std::string(std::size_t(depth), ']'); }

}  // namespace

TEST_CASE("a server answers every hostile value of every field with an error naming it, and serves on",
          "[transport][server][hostile]") {
  RunningServer rs(smallFrames());
  RawClient raw(rs.server.controlEndpoint());
  // The finding itself first.
  for (const char* body : {R"({"type": "set_camera", "ortho": "yes"})", R"({"type": "set_camera", "ortho": null})"}) {
    const json r = raw.ask(body);
    CHECK(r["type"] == "error");
    CHECK_THAT(r["message"].get<std::string>(), Catch::StartsWith("ortho:"));
  }
  // Values no parameter accepts: wrong JSON types, null, ±huge, and nesting within the bound.
  const std::vector<std::string> hostile = {"null", "\"yes\"", "1e308", "-1e308", "{}", "[]", "[null, null, null]",
                                            "[1e308, 1e308, 1e308, 1e308]", nested(8), "\"" + std::string(5000, 'x') + "\""};
  std::size_t asked = 0;
  for (const ParameterDescription& p : parameterDescriptions()) {
    for (const std::string& value : hostile) {
      const std::string body = R"({"type": ")" + std::string(toString(p.request)) + R"(", ")" + std::string(p.name) +
                               R"(": )" + value + "}";
      const json r = raw.ask(body);
      INFO(body.substr(0, 120) << " -> " << r.dump().substr(0, 200));
      // [] is "none" for a crop box or a list of clip planes, and only there.
      if (value == "[]" && (p.type == ParameterType::OptionalNumbers || p.type == ParameterType::NumberLists)) {
        CHECK(r["type"] == "ok");
        continue;
      }
      CHECK(r["type"] == "error");
      CHECK_THAT(r["message"].get<std::string>(), Catch::StartsWith(std::string(p.name) + ":"));
      ++asked;
    }
    // Nesting beyond the bound is refused before the JSON is even parsed.
    const json deep = raw.ask(R"({"type": ")" + std::string(toString(p.request)) + R"(", ")" + std::string(p.name) +
                              R"(": )" + nested(10000) + "}");
    CHECK(deep["type"] == "error");
    CHECK_THAT(deep["message"].get<std::string>(), Catch::StartsWith("json:") && Catch::Contains("nested"));
    // JSON has no NaN or infinity; a client that writes them gets a parse error.
    const json nan = raw.ask(R"({"type": ")" + std::string(toString(p.request)) + R"(", ")" + std::string(p.name) +
                             R"(": NaN})");
    CHECK(nan["type"] == "error");
    CHECK_THAT(nan["message"].get<std::string>(), Catch::StartsWith("request: not valid JSON"));
  }
  CHECK(asked >= 300);
  // The requests that take no fields refuse any, and every field of hello is typed.
  for (const char* body : {R"({"type": "snapshot", "x": 1})", R"({"type": "bye", "window": [0, 1]})",
                           R"({"type": "hello", "client": 5})", R"({"type": "hello", "version": -1})",
                           R"({"type": "hello", "version": "3"})", R"({"type": "hello", "id": {}})",
                           R"({"type": null})", R"({"type": "set_params", "type": 1})"}) {
    const json r = raw.ask(body);
    INFO(body << " -> " << r.dump());
    CHECK(r["type"] == "error");
  }
  // A well-formed request of a type is refused for a field of another (and says which it belongs to).
  const json wrongRequest = raw.ask(R"({"type": "set_params", "azimuth": 10})");
  CHECK_THAT(wrongRequest["message"].get<std::string>(), Catch::Contains("belongs to set_camera"));
  // Requests with ids get them back, whatever the outcome.
  CHECK(raw.ask(R"({"type": "set_params", "id": "q7", "shade": 3})")["id"] == "q7");

  // Still serving, and serving correctly: a viewer gets the frame tilecast render makes.
  CHECK(raw.ask(R"({"type": "hello"})")["type"] == "welcome");
  SubscriberOptions so;
  so.controlEndpoint = rs.server.controlEndpoint();
  Subscriber viewer(so);
  const std::uint64_t epoch = viewer.setCamera(15, 5, 1.2);
  REQUIRE(viewer.waitForComplete(epoch, 20000));
  FrameParameters p = smallFrames().initial;
  p.view = {15, 5, 1.2};
  const FrameRequest r = makeFrameRequest(p, Scene::single(phantom()));
  const Image img = render(r.scene, r.camera, r.settings, r.size);
  TileLevel all;
  all.rgba = img.rgba;
  all.pixelCount = img.width * img.height;
  CHECK(viewer.image().rgba8() == packPixels(all, PixelFormat::Rgba8));
  CHECK(rs.server.stats().errors >= asked);
}

TEST_CASE("a refused request changes nothing: the frame is all of a request or none of it",
          "[transport][server][hostile]") {
  RunningServer rs(smallFrames());
  RawClient raw(rs.server.controlEndpoint());
  // shade is fine, levels is not: shade must not have been applied either.
  CHECK(raw.ask(R"({"type": "set_params", "shade": false, "levels": 99})")["type"] == "error");
  // A tiny step (finding 6) is refused on the wire as on the command line.
  const json tiny = raw.ask(R"({"type": "set_params", "step": 1e-300})");
  CHECK(tiny["type"] == "error");
  CHECK_THAT(tiny["message"].get<std::string>(), Catch::StartsWith("step:") && Catch::Contains("smallest step"));
  const json slow = raw.ask(R"({"type": "set_params", "step": 0.00001})");
  CHECK(slow["type"] == "error");
  CHECK_THAT(slow["message"].get<std::string>(), Catch::StartsWith("step:"));
  SubscriberOptions so;
  so.controlEndpoint = rs.server.controlEndpoint();
  Subscriber viewer(so);
  const std::uint64_t epoch = viewer.setCamera(0, 0, 1.3);
  REQUIRE(viewer.waitForComplete(epoch, 20000));
  const FrameParameters p = smallFrames().initial;  // shade on, the default
  const FrameRequest r = makeFrameRequest(p, Scene::single(phantom()));
  const Image img = render(r.scene, r.camera, r.settings, r.size);
  TileLevel all;
  all.rgba = img.rgba;
  all.pixelCount = img.width * img.height;
  CHECK(viewer.image().rgba8() == packPixels(all, PixelFormat::Rgba8));
}

TEST_CASE("without CURVE only loopback endpoints are served, and a wildcard tile endpoint needs a host to advertise",
          "[transport][server][endpoints]") {
  CHECK(isLoopbackEndpoint("tcp://127.0.0.1:5555"));
  CHECK(isLoopbackEndpoint("tcp://localhost:5555"));
  CHECK(isLoopbackEndpoint("tcp://[::1]:5555"));
  CHECK(isLoopbackEndpoint("ipc:///tmp/x"));
  CHECK(isLoopbackEndpoint("inproc://x"));
  CHECK_FALSE(isLoopbackEndpoint("tcp://0.0.0.0:5555"));
  CHECK_FALSE(isLoopbackEndpoint("tcp://*:5555"));
  CHECK_FALSE(isLoopbackEndpoint("tcp://10.1.2.3:5555"));
  CHECK_FALSE(isLoopbackEndpoint("tcp://eth0:5555"));
  // Finding 9: --bind tcp://0.0.0.0:P advertised tcp://0.0.0.0:P+1, which no remote viewer can use.
  CHECK_THROWS_WITH(advertisedEndpoint("tcp://0.0.0.0:5556", ""), Catch::Contains("--advertise"));
  CHECK_THROWS_WITH(advertisedEndpoint("tcp://*:5556", ""), Catch::Contains("--advertise"));
  CHECK(advertisedEndpoint("tcp://0.0.0.0:5556", "render.example.org") == "tcp://render.example.org:5556");
  CHECK(advertisedEndpoint("tcp://127.0.0.1:5556", "") == "tcp://127.0.0.1:5556");
  // The refusals come before anything binds, so no test here ever listens beyond loopback.
  ServerOptions open = smallFrames();
  open.controlEndpoint = "tcp://0.0.0.0:*";
  CHECK_THROWS_WITH(Server(Scene::single(phantom()), open), Catch::Contains("--insecure") && Catch::Contains("0.0.0.0"));
  open.insecure = true;
  CHECK_THROWS_WITH(Server(Scene::single(phantom()), open), Catch::Contains("--advertise"));
  // A host to advertise replaces the bound one in the welcome, and viewers connect through it.
  ServerOptions advertised = smallFrames();
  advertised.advertiseHost = "localhost";
  RunningServer rs(advertised);
  CHECK_THAT(rs.server.pubEndpoint(), Catch::StartsWith("tcp://localhost:"));
  SubscriberOptions so;
  so.controlEndpoint = rs.server.controlEndpoint();
  Subscriber viewer(so);
  CHECK(json::parse(viewer.welcome())["pub"] == rs.server.pubEndpoint());
  const std::uint64_t epoch = viewer.setCamera(5, 0, 1.2);
  CHECK(viewer.waitForComplete(epoch, 20000));
}
