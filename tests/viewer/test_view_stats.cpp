// Statistics from times passed in: which epochs had their complete level 0 on screen during a
// drag, how old their camera was, and the rates the overlay shows.
#include <catch2/catch.hpp>

#include "model/frame_view.hpp"
#include "model/view_stats.hpp"

using namespace tilecast;
using namespace tilecast::transport;
using namespace tilecast::viewer;

namespace {

const Refinement kRef = Refinement::fromLevels(2);  // one 2 × 2 tile: level 0 is one pixel

Message level(std::uint64_t epoch, int k) {
  Message m;
  m.header.epoch = epoch;
  m.header.width = 2;
  m.header.height = 2;
  m.header.refinement = kRef;
  TileRecord r;
  r.level = std::uint8_t(k);
  r.pixelCount = std::uint32_t(kRef.newPixels(2, 2, k));
  r.pixels.assign(r.pixelCount * 4, 9);
  m.records.push_back(r);
  return m;
}

// Epoch e asked for at askedMs, its level 0 in and on screen at shownMs.
void preview(ViewStats& s, FrameView& v, std::uint64_t e, double askedMs, double shownMs) {
  s.requestAcknowledged(e, askedMs, askedMs + 1);
  v.apply(level(e, 0), false);
  s.messageApplied(v, 100, 16, shownMs - 1);
  s.displayed(v, shownMs);
}

}  // namespace

TEST_CASE("a drag counts the epochs whose level 0 was shown with a camera at most 100 ms old",
          "[viewer][stats]") {
  ViewStats s;
  FrameView v;
  s.connected(0);
  s.dragStarted(1000);
  preview(s, v, 1, 1000, 1030);  // 30 ms: fresh
  preview(s, v, 2, 1016, 1150);  // 134 ms: shown, too old to count
  preview(s, v, 3, 1900, 1990);  // 90 ms: fresh
  s.displayed(v, 1995);          // the same epoch again counts once
  s.dragEnded(2000);
  preview(s, v, 4, 2000, 2050);  // after the drag
  const DragSummary d = s.lastDrag();
  CHECK(d.durationMs == Approx(1000));
  CHECK(d.previews == 3);
  CHECK(d.freshPreviews == 2);
  CHECK(d.previewFps == Approx(2.0));
  CHECK(d.maxCameraAgeMs == Approx(134));
  CHECK(d.medianCameraAgeMs == Approx(90));
  CHECK(d.medianReplyMs == Approx(1));
}

TEST_CASE("an epoch another viewer asked for is shown but never counts as fresh", "[viewer][stats]") {
  ViewStats s;
  FrameView v;
  s.connected(0);
  s.dragStarted(0);
  v.apply(level(7, 0), false);
  s.messageApplied(v, 10, 16, 5);
  s.displayed(v, 6);
  s.dragEnded(1000);
  CHECK(s.lastDrag().previews == 1);
  CHECK(s.lastDrag().freshPreviews == 0);
}

TEST_CASE("frame times count from the UI event, even when the server's ok comes after the tiles",
          "[viewer][stats]") {
  ViewStats s;
  FrameView v;
  s.connected(0);
  v.apply(level(3, 0), false);
  s.messageApplied(v, 50, 4, 120);  // a quarter of the pixels
  s.requestAcknowledged(3, 100, 125);
  v.apply(level(3, 1), false);
  s.messageApplied(v, 50, 12, 160);
  const FrameTimes f = s.frame();
  CHECK(f.epoch == 3);
  CHECK(f.firstPixelMs == Approx(20));
  CHECK(f.pixels30Ms == Approx(60));
  CHECK(f.completeMs == Approx(60));
  CHECK(f.compressionRatio() == Approx(16.0 / 100));
}

TEST_CASE("the first frame after connecting counts from the connection", "[viewer][stats]") {
  ViewStats s;
  FrameView v;
  s.connected(500);
  v.apply(level(9, 0), false);
  s.messageApplied(v, 10, 4, 540);
  CHECK(s.frame().firstPixelMs == Approx(40));
}

TEST_CASE("rates cover the last second", "[viewer][stats]") {
  ViewStats s;
  FrameView v;
  s.connected(0);
  for (int i = 0; i < 10; ++i) {
    v.apply(level(std::uint64_t(i + 1), 0), false);
    s.messageApplied(v, 1000, 4, 100.0 * i);
    s.displayed(v, 100.0 * i + 1);
  }
  CHECK(s.messagesPerSecond(950) == Approx(10));
  CHECK(s.bytesPerSecond(950) == Approx(10000));
  CHECK(s.messagesPerSecond(1450) == Approx(5));  // 500 .. 900
  CHECK(s.previewsPerSecond(1450) == Approx(5));
  CHECK(s.framesShown() == 10);
}
