// A viewer's progressive image: tile-levels and fills applied in order, snapshots restating tiles.
#include <catch2/catch.hpp>

#include <cstring>

#include "tilecast/transport/progressive_image.hpp"

using namespace tilecast;
using namespace tilecast::transport;

namespace {

constexpr int kW = 19, kH = 10;                       // 3 × 2 tiles of 8, the last column 3 wide,
const Refinement kRef = Refinement::fromLevels(4);  // the last row 2 high

TileRecord fill(std::uint16_t tileX, std::uint16_t tileY, std::vector<std::uint8_t> pixel,
                PixelFormat format = PixelFormat::Rgba8) {
  TileRecord r;
  r.tileX = tileX;
  r.tileY = tileY;
  r.codec = Codec::Fill;
  r.format = format;
  const int w = std::min(8, kW - tileX * 8), h = std::min(8, kH - tileY * 8);
  r.pixelCount = std::uint32_t(w * h);
  r.pixels = std::move(pixel);
  return r;
}

TileRecord level(std::uint16_t tileX, std::uint16_t tileY, std::uint8_t k, std::uint8_t grey) {
  TileRecord r;
  r.tileX = tileX;
  r.tileY = tileY;
  r.level = k;
  const int w = std::min(8, kW - tileX * 8), h = std::min(8, kH - tileY * 8);
  r.pixelCount = std::uint32_t(kRef.newPixels(w, h, k));
  for (std::uint32_t i = 0; i < r.pixelCount; ++i) r.pixels.insert(r.pixels.end(), {grey, grey, grey, 255});
  return r;
}

const std::uint8_t* pixelAt(const std::vector<std::uint8_t>& rgba, int x, int y) {
  return &rgba[(std::size_t(y) * kW + std::size_t(x)) * 4];
}

}  // namespace

TEST_CASE("a fill completes its tile with one pixel", "[transport][progressive-image][fill]") {
  ProgressiveImage img(1, kW, kH, kRef);
  img.apply(fill(2, 1, {10, 20, 30, 40}));  // the 3 × 2 corner tile
  CHECK(img.bestLevel(2, 1) == kRef.levels - 1);
  CHECK(img.pixelsKnown() == 6);
  std::vector<std::uint8_t> rgba = img.rgba8();
  for (int y = 8; y < 10; ++y)
    for (int x = 16; x < 19; ++x) CHECK(std::memcmp(pixelAt(rgba, x, y), "\x0a\x14\x1e\x28", 4) == 0);
  CHECK(pixelAt(rgba, 15, 9)[0] == 0);  // its neighbour is still unknown
  // A float fill is quantised as RGBA8 pixels are.
  std::vector<std::uint8_t> f(16);
  const float v[4] = {0.5f, 1.5f, -1.f, 1.f};
  std::memcpy(f.data(), v, 16);
  img.apply(fill(0, 0, f, PixelFormat::RgbaF32));
  rgba = img.rgba8();
  CHECK(std::memcmp(pixelAt(rgba, 7, 7), "\x80\xff\x00\xff", 4) == 0);
  CHECK(img.pixelsKnown() == 6 + 64);
  // A repeated fill is nothing new; a fill that does not fit the tile is rejected.
  img.apply(fill(0, 0, f, PixelFormat::RgbaF32));
  CHECK(img.pixelsKnown() == 6 + 64);
  TileRecord wrong = fill(1, 0, {1, 2, 3, 4});
  wrong.pixelCount = 1;  // the count of level 0, not of the tile
  CHECK_THROWS_AS(img.apply(wrong), DecodeError);
  // The other tiles by levels and fills: then the frame is complete.
  for (std::uint8_t k = 0; k < kRef.levels; ++k) img.apply(level(1, 0, k, 100));
  img.apply(fill(2, 0, {7, 7, 7, 7}));
  img.apply(fill(0, 1, {8, 8, 8, 8}));
  CHECK_FALSE(img.complete());
  img.apply(fill(1, 1, {9, 9, 9, 9}));
  CHECK(img.complete());
  CHECK(img.pixelsKnown() == kW * kH);
}

TEST_CASE("a snapshot's fill replaces what the tile had", "[transport][progressive-image][fill]") {
  ProgressiveImage img(1, kW, kH, kRef);
  img.apply(level(0, 0, 0, 50));
  img.apply(level(0, 0, 1, 60));
  CHECK(img.pixelsKnown() == 4);
  img.apply(fill(0, 0, {1, 2, 3, 4}), true);
  CHECK(img.pixelsKnown() == 64);
  CHECK(img.bestLevel(0, 0) == kRef.levels - 1);
  CHECK(std::memcmp(pixelAt(img.rgba8(), 4, 4), "\x01\x02\x03\x04", 4) == 0);
  // And a snapshot's levels replace a fill.
  img.apply(level(0, 0, 0, 70), true);
  CHECK(img.pixelsKnown() == 1);
  CHECK(img.bestLevel(0, 0) == 0);
  CHECK(pixelAt(img.rgba8(), 4, 4)[0] == 70);
}

TEST_CASE("one tile written alone is that tile of the whole image, in either fill", "[transport][progressive-image]") {
  ProgressiveImage img(1, kW, kH, kRef);
  img.apply(level(0, 0, 0, 10));
  img.apply(level(0, 0, 1, 50));
  img.apply(fill(2, 1, {1, 2, 3, 4}));
  for (Fill f : {Fill::Replicate, Fill::Bilinear}) {
    const std::vector<std::uint8_t> whole = img.rgba8(f);
    std::vector<std::uint8_t> one(whole.size(), 77);
    const std::vector<std::uint8_t> untouched(4, 77);
    img.tileRgba8(0, f, one.data());
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const bool inTile = x < 8 && y < 8;
        CHECK(std::memcmp(pixelAt(one, x, y), inTile ? pixelAt(whole, x, y) : untouched.data(), 4) == 0);
      }
  }
}

TEST_CASE("every pixel of every level lands where forEachNewPixel puts it, in both pixel formats",
          "[transport][progressive-image]") {
  for (PixelFormat format : {PixelFormat::Rgba8, PixelFormat::RgbaF32}) {
    ProgressiveImage img(1, kW, kH, kRef);
    std::vector<std::uint8_t> expected(std::size_t(kW) * kH * 4, 0);
    std::uint32_t serial = 0;  // each pixel a different colour, so a misplaced one shows
    for (int k = 0; k < kRef.levels; ++k)
      for (std::uint16_t ty = 0; ty < 2; ++ty)
        for (std::uint16_t tx = 0; tx < 3; ++tx) {
          TileRecord r;
          r.tileX = tx, r.tileY = ty, r.level = std::uint8_t(k), r.format = format;
          const int w = std::min(8, kW - tx * 8), h = std::min(8, kH - ty * 8);
          r.pixelCount = std::uint32_t(kRef.newPixels(w, h, k));
          forEachNewPixel(kRef, w, h, k, [&](int x, int y) {
            const std::uint8_t c[4] = {std::uint8_t(serial), std::uint8_t(serial >> 8), std::uint8_t(k), 255};
            ++serial;
            std::memcpy(&expected[(std::size_t(ty * 8 + y) * kW + std::size_t(tx * 8 + x)) * 4], c, 4);
            for (std::uint8_t v : c) {
              if (format == PixelFormat::Rgba8) {
                r.pixels.push_back(v);
                continue;
              }
              const float f = float(v) / 255.f;
              const auto* b = reinterpret_cast<const std::uint8_t*>(&f);
              r.pixels.insert(r.pixels.end(), b, b + 4);
            }
          });
          img.apply(r);
        }
    CHECK(img.complete());
    CHECK(img.rgba8(Fill::Replicate) == expected);
  }
}
