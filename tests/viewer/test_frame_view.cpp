// The viewer's picture: messages applied in order, stale epochs dropped, the display filled from
// coarser pixels tile by tile, and only the rows that changed marked for upload.
#include <catch2/catch.hpp>

#include <cstring>

#include "model/frame_view.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using namespace tilecast::viewer;

namespace {

constexpr int kW = 16, kH = 12;  // 2 × 2 tiles of 8 (the bottom row 4 high), 4 levels
const Refinement kRef = Refinement::fromLevels(4);

TileRecord level(int tx, int ty, int k, std::uint8_t grey) {
  TileRecord r;
  r.tileX = std::uint16_t(tx);
  r.tileY = std::uint16_t(ty);
  r.level = std::uint8_t(k);
  const int w = std::min(8, kW - tx * 8), h = std::min(8, kH - ty * 8);
  r.pixelCount = std::uint32_t(kRef.newPixels(w, h, k));
  for (std::uint32_t i = 0; i < r.pixelCount; ++i) r.pixels.insert(r.pixels.end(), {grey, grey, grey, 255});
  return r;
}

Message message(std::uint64_t epoch, std::vector<TileRecord> records) {
  Message m;
  m.header.epoch = epoch;
  m.header.width = kW;
  m.header.height = kH;
  m.header.refinement = kRef;
  m.records = std::move(records);
  return m;
}

std::uint8_t greyAt(const FrameView& v, int x, int y) { return v.display()[(std::size_t(y) * kW + x) * 4]; }

}  // namespace

TEST_CASE("level 0 of every tile makes a whole blocky picture, which sharpens in place", "[viewer][frame-view]") {
  FrameView v;
  REQUIRE(v.apply(message(1, {level(0, 0, 0, 10), level(1, 0, 0, 20), level(0, 1, 0, 30)}), false));
  CHECK_FALSE(v.level0Complete());
  CHECK(v.tilesWithLevel0() == 3);
  v.apply(message(1, {level(1, 1, 0, 40)}), false);
  CHECK(v.level0Complete());
  CHECK_FALSE(v.complete());
  // Every pixel of a tile shows its one level-0 pixel.
  CHECK(greyAt(v, 7, 7) == 10);
  CHECK(greyAt(v, 8, 0) == 20);
  CHECK(greyAt(v, 15, 11) == 40);
  // Level 1 of tile (0, 0) replaces three of its quadrants with their own pixel.
  v.apply(message(1, {level(0, 0, 1, 90)}), false);
  CHECK(greyAt(v, 3, 3) == 10);
  CHECK(greyAt(v, 4, 3) == 90);
  CHECK(greyAt(v, 7, 7) == 90);
  CHECK(greyAt(v, 8, 0) == 20);  // other tiles untouched
}

TEST_CASE("the finished frame is the image the pixels make, and equals ProgressiveImage's", "[viewer][frame-view]") {
  FrameView v;
  for (int k = 0; k < kRef.levels; ++k)
    v.apply(message(1, {level(0, 0, k, std::uint8_t(k)), level(1, 0, k, 7), level(0, 1, k, 8), level(1, 1, k, 9)}),
            false);
  REQUIRE(v.complete());
  CHECK(v.display() == v.image().rgba8());
  CHECK(greyAt(v, 1, 1) == 3);  // pixel (1, 1) is first rendered at level 3
  CHECK(greyAt(v, 0, 0) == 0);
}

TEST_CASE("messages of an older epoch are dropped; a newer epoch keeps the old pixels until its own arrive",
          "[viewer][frame-view]") {
  FrameView v;
  v.apply(message(5, {level(0, 0, 0, 50), level(1, 0, 0, 50), level(0, 1, 0, 50), level(1, 1, 0, 50)}), false);
  CHECK_FALSE(v.apply(message(4, {level(0, 0, 0, 99)}), false));
  CHECK(v.staleMessages() == 1);
  CHECK(greyAt(v, 0, 0) == 50);
  REQUIRE(v.apply(message(6, {level(1, 1, 0, 60)}), false));
  CHECK(v.epoch() == 6);
  CHECK(v.tilesWithLevel0() == 1);
  CHECK(greyAt(v, 15, 11) == 60);
  CHECK(greyAt(v, 0, 0) == 50);  // no flash of black while the new frame arrives
  CHECK(v.image().rgba8()[0] == 0);  // but the new frame itself knows nothing there
}

TEST_CASE("only the rows of the tiles a message touched are marked for upload", "[viewer][frame-view]") {
  FrameView v;
  v.apply(message(1, {level(0, 0, 0, 1)}), false);
  CHECK(v.takeResized());
  CHECK_FALSE(v.takeResized());
  DirtyRows d = v.takeDirty();
  CHECK((d.y0 == 0 && d.y1 == kH));  // a new size: everything
  CHECK(v.takeDirty().empty());
  v.apply(message(1, {level(1, 1, 0, 2)}), false);
  d = v.takeDirty();
  CHECK((d.y0 == 8 && d.y1 == 12));
  v.apply(message(2, {level(0, 0, 0, 3)}), false);  // a new epoch of the same size
  CHECK_FALSE(v.takeResized());
  d = v.takeDirty();
  CHECK((d.y0 == 0 && d.y1 == 8));
}

TEST_CASE("records that do not fit are counted, not thrown, and the picture stays right", "[viewer][frame-view]") {
  FrameView v;
  v.apply(message(1, {level(0, 0, 0, 10)}), false);
  v.apply(message(1, {level(0, 0, 2, 77), level(5, 5, 0, 1)}), false);  // a level skipped, a tile outside
  CHECK(v.malformedRecords() == 2);
  CHECK(greyAt(v, 2, 2) == 10);
}

TEST_CASE("changing the fill redraws the missing pixels of every tile", "[viewer][frame-view]") {
  FrameView v(Fill::Replicate);
  v.apply(message(1, {level(0, 0, 0, 0), level(0, 0, 1, 200)}), false);
  CHECK(greyAt(v, 2, 0) == 0);
  v.takeDirty();
  v.setFill(Fill::Bilinear);
  CHECK(greyAt(v, 2, 0) == 100);  // halfway between 0 at x = 0 and 200 at x = 4
  CHECK(v.display() == v.image().rgba8(Fill::Bilinear));
  CHECK_FALSE(v.takeDirty().empty());
}

TEST_CASE("reset forgets the frame: a new connection's small epochs are applied", "[viewer][frame-view]") {
  FrameView v;
  v.apply(message(40, {level(0, 0, 0, 1)}), false);
  v.reset();
  REQUIRE(v.apply(message(1, {level(0, 0, 0, 2)}), false));
  CHECK(v.epoch() == 1);
}
