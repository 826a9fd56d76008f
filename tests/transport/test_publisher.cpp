// The publisher: what a rendered frame turns into on the wire, read back through its snapshot
// (which holds exactly what was published).
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <future>
#include <vector>

#include "tilecast/tilecast.hpp"
#include "tilecast/transport/progressive_image.hpp"
#include "tilecast/transport/publisher.hpp"

using namespace tilecast;
using namespace tilecast::transport;

namespace {

struct Published {
  ProgressiveImage image;
  PublisherStats stats;
  std::uint32_t fills = 0, records = 0;
  std::size_t snapshotMessages = 0;
};

// Renders one frame into a publisher bound to an ephemeral loopback port and decodes the snapshot
// taken once the frame is done.
Published publish(Engine& engine, const FrameRequest& r, bool holdUntilComplete) {
  PublisherOptions o;
  o.holdUntilComplete = holdUntilComplete;
  auto publisher = std::make_shared<Publisher>(o);
  publisher->beginFrame(r.epoch, r.size.width, r.size.height, r.refinement);
  RenderHandle h = engine.render(r, publisher);
  h.wait();
  REQUIRE_FALSE(h.stats().cancelled);
  Publisher::Snapshot s = publisher->snapshot();  // served after everything queued was sent
  Published out{ProgressiveImage(r.epoch, r.size.width, r.size.height, r.refinement), publisher->stats()};
  out.snapshotMessages = s.messages.size();
  for (const auto& bytes : s.messages) {
    const Message m = decodeMessage(bytes);
    for (const TileRecord& rec : m.records) {
      out.image.apply(rec, true);
      out.fills += rec.fill();
      ++out.records;
    }
  }
  return out;
}

}  // namespace

TEST_CASE("empty tiles are published as fills: the same image in fewer bytes", "[transport][publisher][fill]") {
  auto v = std::make_shared<const Volume>(makeSheppLogan(48));
  Engine engine(Scene::single(v), EngineOptions{2});
  FrameRequest r;
  r.epoch = 3;
  r.camera = Camera::orbit(v->grid(), 20, 10, 0.5);
  r.scene = Scene::single(v, defaultTransferFunction(*v));
  r.size = {100, 75};
  r.refinement = Refinement::fromLevels(4);
  const Image expected = render(r.scene, r.camera, r.settings, r.size);
  TileLevel all;
  all.rgba = expected.rgba;
  all.pixelCount = expected.width * expected.height;
  const std::vector<std::uint8_t> expectedRgba8 = packPixels(all, PixelFormat::Rgba8);
  const int tiles = 13 * 10;

  FrameRequest plain = r;
  plain.emptyTiles = false;
  const Published without = publish(engine, plain, false);
  CHECK(without.fills == 0);
  CHECK(without.records == std::uint32_t(tiles * 4));
  CHECK(without.image.rgba8() == expectedRgba8);

  for (bool hold : {false, true}) {
    INFO("holdUntilComplete " << hold);
    const Published with = publish(engine, r, hold);
    // A fill completes its tile: the frame is complete, and a held frame is sent as one message.
    REQUIRE(with.image.complete());
    CHECK(with.image.rgba8() == expectedRgba8);
    CHECK(with.fills > std::uint32_t(tiles / 3));
    CHECK(with.records == (tiles - with.fills) * 4 + with.fills);
    if (hold) CHECK(with.stats.messages == 1);
    // The same pixels are accounted for, in far fewer bytes.
    CHECK(with.stats.rawBytes == without.stats.rawBytes);
    CHECK(with.stats.rawBytes == std::uint64_t(r.size.width) * r.size.height * 4);
    CHECK(with.stats.bytes < without.stats.bytes);
    CHECK(with.stats.records == with.records);
  }
}

TEST_CASE("a frame's first message goes out on its own delay, the later ones on theirs",
          "[transport][publisher]") {
  // A frame's first message is due after maxBatchDelayMs (here at once), the others after
  // laterBatchDelayMs (here far longer than the test): so after the first message, the rest of
  // the frame waits for its last tile-level and goes as one message, marked complete.
  std::promise<void> firstSent, secondSent;
  std::atomic<int> published{0};
  PublisherOptions o;
  o.maxBatchBytes = 1 << 30;
  o.maxBatchDelayMs = 0;
  o.laterBatchDelayMs = 600000;
  o.onPublished = [&] {
    const int n = published.fetch_add(1);
    if (n == 0) firstSent.set_value();
    if (n == 1) secondSent.set_value();
  };
  Publisher publisher(o);
  const Refinement ref = Refinement::fromLevels(2);  // 2-pixel tiles: levels of 1 and 3 pixels
  publisher.beginFrame(7, 4, 2, ref);                // 2 × 1 tiles
  auto level = [&](int tileX, int k) {
    const int n = ref.newPixels(2, 2, k);
    const std::vector<float> rgba(std::size_t(4 * n), 0.5f), value(std::size_t(n), 0.5f);
    TileLevel t;
    t.epoch = 7, t.tileX = tileX, t.x0 = 2 * tileX, t.width = 2, t.height = 2, t.level = k, t.refinement = ref;
    t.rgba = rgba, t.value = value, t.pixelCount = n;
    publisher.deliver(t);
  };
  level(0, 0);
  firstSent.get_future().wait();
  // A later tile-level opens the frame's second message, which is not due for minutes: nothing
  // is sent while the test waits (with one delay for every message, it would go at once).
  level(1, 0);
  auto second = secondSent.get_future();
  CHECK(second.wait_for(std::chrono::milliseconds(200)) == std::future_status::timeout);
  level(0, 1);
  level(1, 1);  // the frame's last: the open message goes now
  second.wait();
  const Publisher::Snapshot s = publisher.snapshot();  // served once everything queued was sent
  CHECK(publisher.stats().messages == 2);
  CHECK(publisher.stats().completeEpoch == 7);
  std::size_t records = 0;
  for (const auto& bytes : s.messages) records += decodeMessage(bytes).records.size();
  CHECK(records == 4);
}
