// The publisher: what a rendered frame turns into on the wire, read back through its snapshot
// (which holds exactly what was published).
#include <catch2/catch.hpp>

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
