// CURVE encryption and ZAP authentication (finding 10 of issue 12): certificates in ZeroMQ's
// format, a server that admits only the keys in its allow folder, and one that lives on whoever
// knocks.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>
#include <zmq.hpp>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/server.hpp"
#include "tilecast/transport/subscriber.hpp"
#include "../error_text.hpp"

using namespace tilecast;
using namespace tilecast::transport;
namespace fs = std::filesystem;
using nlohmann::json;

using tilecast::test::errorOf;

namespace {
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() / ("tilecast-curve-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::shared_ptr<const Volume> phantom() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(32));
  return v;
}

// Waits for a condition the server reaches on its own thread; false after `timeoutMs`.
bool eventually(const std::function<bool()>& done, double timeoutMs = 5000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(long(timeoutMs));
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace

TEST_CASE("key pairs are written in ZeroMQ's certificate format, the secret one private", "[transport][curve]") {
  if (!curveAvailable()) {
    WARN("libzmq without CURVE: nothing to test");
    return;
  }
  TempDir dir;
  const CurveKeyPair keys = generateCurveKeyPair();
  CHECK(keys.publicKey.size() == 40);
  CHECK(keys.secretKey.size() == 40);
  writeCurveCertificates(dir.path / "server", keys);
  struct stat st {};
  REQUIRE(::stat((dir.path / "server.key").c_str(), &st) == 0);
  CHECK((st.st_mode & 0777) == 0600);
  const CurveKeyPair secret = readCurveCertificate(dir.path / "server.key");
  CHECK(secret.publicKey == keys.publicKey);
  CHECK(secret.secretKey == keys.secretKey);
  const CurveKeyPair pub = readCurveCertificate(dir.path / "server.pub");
  CHECK(pub.publicKey == keys.publicKey);
  CHECK(pub.secretKey.empty());
  // The format pyzmq's zmq.auth and CZMQ read: a "curve" section with quoted keys.
  std::ifstream in(dir.path / "server.pub");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK_THAT(text, Catch::Contains("curve\n    public-key = \"" + keys.publicKey + "\""));
  // Never overwritten; malformed certificates are refused naming the file and the line.
  CHECK_THAT(errorOf([&] { writeCurveCertificates(dir.path / "server", generateCurveKeyPair()); }),
             Catch::Contains("server") && Catch::Contains("not overwriting"));
  std::ofstream(dir.path / "bad.pub") << "curve\n    public-key = \"tooshort\"\n";
  CHECK_THAT(errorOf([&] { readCurveCertificate(dir.path / "bad.pub"); }),
             Catch::Contains("bad.pub") && Catch::Contains("public-key"));
  std::ofstream(dir.path / "empty.pub") << "metadata\n";
  CHECK_THAT(errorOf([&] { readCurveCertificate(dir.path / "empty.pub"); }), Catch::Contains("no public-key"));
  CHECK_THAT(errorOf([&] { readAllowedKeys(dir.path / "missing"); }), Catch::Contains("not a directory"));
}

TEST_CASE("a CURVE server admits only allowed keys: unknown and keyless clients get nothing, and it serves on",
          "[transport][curve][server]") {
  if (!curveAvailable()) {
    WARN("libzmq without CURVE: nothing to test");
    return;
  }
  TempDir dir;
  fs::create_directories(dir.path / "allow");
  const CurveKeyPair serverKeys = generateCurveKeyPair(), alice = generateCurveKeyPair(),
                     mallory = generateCurveKeyPair();
  writeCurveCertificates(dir.path / "allow" / "alice", alice);
  fs::remove(dir.path / "allow" / "alice.key");  // the allow folder holds public certificates only

  ServerOptions o;
  o.controlEndpoint = "tcp://127.0.0.1:*";
  o.initial.size = {40, 32};
  o.initial.refinement = Refinement::fromLevels(3);
  o.threads = 2;
  o.curve = CurveServerOptions{serverKeys, dir.path / "allow"};
  Server server(Scene::single(phantom()), o);
  std::thread serving([&] { server.run(); });
  CHECK(server.stats().allowedKeys == 1);

  auto client = [&](const std::optional<CurveKeyPair>& key) {
    SubscriberOptions so;
    so.controlEndpoint = server.controlEndpoint();
    so.connectTimeoutMs = 1500;
    if (key) so.curve = CurveClientOptions{*key, serverKeys.publicKey};
    return so;
  };
  {
    Subscriber allowed(client(alice));
    const std::uint64_t epoch = allowed.setCamera(20, 10, 1.2);
    REQUIRE(allowed.waitForComplete(epoch, 20000));
    CHECK(allowed.image().complete());
  }
  // An unknown key: the ZAP handler refuses the handshake, so hello is never answered.
  CHECK_THAT(errorOf([&] { Subscriber s(client(mallory)); }), Catch::Contains("no answer"));
  // No key at all: a plain client cannot even start the handshake.
  CHECK_THAT(errorOf([&] { Subscriber s(client(std::nullopt)); }), Catch::Contains("no answer"));
  // A keyless SUB on the tile port receives nothing, though frames are being published.
  {
    zmq::context_t ctx;
    zmq::socket_t sub(ctx, zmq::socket_type::sub);
    sub.set(zmq::sockopt::linger, 0);
    sub.set(zmq::sockopt::subscribe, "");
    sub.connect(server.pubEndpoint());
    Subscriber allowed(client(alice));
    for (int i = 0; i < 3; ++i) {
      const std::uint64_t epoch = allowed.setCamera(30.0 + i, 0, 1.2);
      REQUIRE(allowed.waitForComplete(epoch, 20000));
    }
    zmq::message_t m;
    CHECK_FALSE(sub.recv(m, zmq::recv_flags::dontwait));
  }
  // The unknown key reached the ZAP handler and was refused there (a keyless client fails the
  // handshake before it, on the mechanism).
  CHECK(eventually([&] { return server.stats().refused >= 1; }));

  // The allow folder is re-read on request (SIGHUP in tilecast serve): mallory is admitted now.
  writeCurveCertificates(dir.path / "allow" / "mallory", mallory);
  fs::remove(dir.path / "allow" / "mallory.key");
  server.reloadAllowList();
  REQUIRE(eventually([&] { return server.stats().allowedKeys == 2; }));
  {
    Subscriber nowAllowed(client(mallory));
    const std::uint64_t epoch = nowAllowed.setCamera(40, 0, 1.2);
    CHECK(nowAllowed.waitForComplete(epoch, 20000));
  }
  server.stop();
  serving.join();
}
