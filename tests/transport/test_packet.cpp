// The tile wire format: round trips, and every malformed message rejected without harm.
#include <catch2/catch.hpp>

#include <cstring>
#include <random>
#include <span>

#include "tilecast/transport/packet.hpp"

using namespace tilecast;
using namespace tilecast::transport;

namespace {

// A synthetic tile-level of `tile` in a width × height frame, with smooth (compressible) colours.
struct FakeTileLevel {
  std::vector<float> rgba, value;
  TileLevel t;
  FakeTileLevel(int width, int height, Refinement ref, int tileX, int tileY, int level, unsigned seed,
                bool noisy = true) {
    t.tileX = tileX;
    t.tileY = tileY;
    t.x0 = tileX * ref.tileSize;
    t.y0 = tileY * ref.tileSize;
    t.width = std::min(ref.tileSize, width - t.x0);
    t.height = std::min(ref.tileSize, height - t.y0);
    t.level = level;
    t.refinement = ref;
    t.pixelCount = ref.newPixels(t.width, t.height, level);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-0.1f, 1.1f);  // out-of-range values must clamp
    for (int i = 0; i < t.pixelCount; ++i) {
      float base = float(i % 7) / 7.f;
      rgba.insert(rgba.end(), {base, base * 0.5f, noisy ? u(rng) : base, 1.f});
      value.push_back(base);
    }
    t.rgba = rgba;
    t.value = value;
  }
};

MessageHeader headerFor(int width, int height, Refinement ref) {
  MessageHeader h;
  h.epoch = 42;
  h.sequence = 7;
  h.width = std::uint16_t(width);
  h.height = std::uint16_t(height);
  h.refinement = ref;
  return h;
}

std::vector<std::uint8_t> sampleMessage(Codec codec, PixelFormat format = PixelFormat::Rgba8) {
  const Refinement ref = Refinement::fromLevels(4);
  MessageBuilder b({format, codec, 3});
  b.begin(headerFor(30, 20, ref));
  for (int level = 0; level < 4; ++level) {
    FakeTileLevel f(30, 20, ref, 3, 2, level, unsigned(level));  // a partial edge tile (6 × 4)
    b.add(3, 2, std::uint8_t(level), std::uint32_t(f.t.pixelCount), packPixels(f.t, format));
  }
  FakeTileLevel one(30, 20, ref, 2, 1, 0, 5);  // an empty 8 × 8 tile: its fill
  b.addFill(2, 1, 64, packPixels(one.t, format));
  return b.finish(kFlagFrameComplete);
}

}  // namespace

TEST_CASE("tile messages round-trip for every codec and pixel format", "[transport][packet]") {
  const Refinement ref = Refinement::fromLevels(4);
  for (Codec codec : {Codec::None, Codec::Lz4, Codec::Zstd})
    for (PixelFormat format : {PixelFormat::Rgba8, PixelFormat::RgbaF32}) {
      MessageBuilder b({format, codec, 5});
      MessageHeader h = headerFor(61, 45, ref);
      b.begin(h);
      std::vector<FakeTileLevel> sent;
      for (int ty = 0; ty < 6; ++ty)
        for (int tx = 0; tx < 8; ++tx)
          for (int level = 0; level < 4; ++level) {
            sent.emplace_back(61, 45, ref, tx, ty, level, unsigned(tx * 100 + ty * 10 + level));
            const TileLevel& t = sent.back().t;
            b.add(std::uint16_t(tx), std::uint16_t(ty), std::uint8_t(level), std::uint32_t(t.pixelCount),
                  packPixels(t, format));
          }
      std::vector<std::uint8_t> bytes = b.finish(kFlagFrameComplete);
      Message m = decodeMessage(bytes);
      INFO("codec " << toString(codec) << " format " << int(format));
      CHECK(m.header.epoch == 42);
      CHECK(m.header.sequence == 7);
      CHECK(m.header.flags == kFlagFrameComplete);
      CHECK(m.header.width == 61);
      CHECK(m.header.refinement.levels == 4);
      REQUIRE(m.records.size() == sent.size());
      for (std::size_t i = 0; i < sent.size(); ++i) {
        const TileLevel& t = sent[i].t;
        REQUIRE(m.records[i].tileX == t.tileX);
        REQUIRE(m.records[i].level == t.level);
        REQUIRE(m.records[i].pixelCount == std::uint32_t(t.pixelCount));
        REQUIRE(m.records[i].pixels == packPixels(t, format));
      }
      if (format == PixelFormat::RgbaF32) {
        // Float pixels carry the engine's values exactly.
        float first;
        std::memcpy(&first, m.records[5].pixels.data() + 8, 4);
        CHECK(first == sent[5].rgba[2]);
      }
    }
}

TEST_CASE("a tile-level with no new pixels round-trips as an empty record", "[transport][packet]") {
  // In a 9 × 9 frame of 8-pixel tiles, tile (1, 1) is one pixel: levels 1..3 add none.
  const Refinement ref = Refinement::fromLevels(4);
  for (Codec codec : {Codec::None, Codec::Lz4, Codec::Zstd}) {
    INFO("codec " << toString(codec));
    MessageBuilder b({PixelFormat::Rgba8, codec, 3});
    b.begin(headerFor(9, 9, ref));
    for (int level = 0; level < 4; ++level) {
      FakeTileLevel f(9, 9, ref, 1, 1, level, unsigned(level));
      REQUIRE(f.t.pixelCount == (level == 0 ? 1 : 0));
      b.add(1, 1, std::uint8_t(level), std::uint32_t(f.t.pixelCount), packPixels(f.t, PixelFormat::Rgba8));
    }
    Message m = decodeMessage(b.finish(kFlagFrameComplete));
    REQUIRE(m.records.size() == 4);
    CHECK(m.records[0].pixels.size() == 4);
    for (int level = 1; level < 4; ++level) CHECK(m.records[std::size_t(level)].pixels.empty());
  }
}

TEST_CASE("RGBA8 packing rounds and clamps like the PNG writer", "[transport][packet]") {
  TileLevel t;
  std::vector<float> rgba = {0.f, 1.f, 0.5f, 0.25f, -3.f, 7.f, NAN, 1.f / 255.f};
  t.rgba = rgba;
  t.pixelCount = 2;
  std::vector<std::uint8_t> p = packPixels(t, PixelFormat::Rgba8);
  CHECK(p == std::vector<std::uint8_t>{0, 255, 128, 64, 0, 255, 0, 1});
}

TEST_CASE("compression shrinks smooth tiles and never grows any", "[transport][packet]") {
  const Refinement ref = Refinement::fromLevels(5);
  auto message = [&](Codec codec, bool noisy) {
    MessageBuilder b({PixelFormat::Rgba8, codec, 3});
    b.begin(headerFor(64, 64, ref));
    for (int level = 0; level < 5; ++level) {
      FakeTileLevel f(64, 64, ref, 1, 1, level, 9, noisy);
      b.add(1, 1, std::uint8_t(level), std::uint32_t(f.t.pixelCount), packPixels(f.t, PixelFormat::Rgba8));
    }
    return b.finish().size();
  };
  for (bool noisy : {false, true}) {
    std::size_t none = message(Codec::None, noisy);
    INFO("noisy " << noisy);
    CHECK(message(Codec::Lz4, noisy) <= none);
    CHECK(message(Codec::Zstd, noisy) <= none);
    if (!noisy) {
      CHECK(message(Codec::Lz4, noisy) < none * 3 / 4);
      CHECK(message(Codec::Zstd, noisy) < none / 2);
    }
  }
}

TEST_CASE("truncated and corrupted messages are rejected, never crash", "[transport][packet][malformed]") {
  for (Codec codec : {Codec::None, Codec::Lz4, Codec::Zstd}) {
    const std::vector<std::uint8_t> good = sampleMessage(codec);
    REQUIRE_NOTHROW(decodeMessage(good));
    for (std::size_t n = 0; n < good.size(); ++n) {
      std::vector<std::uint8_t> cut(good.begin(), good.begin() + std::ptrdiff_t(n));
      REQUIRE_THROWS_AS(decodeMessage(cut), DecodeError);
    }
    std::vector<std::uint8_t> longer = good;
    longer.push_back(0);
    CHECK_THROWS_WITH(decodeMessage(longer), Catch::Contains("after the last record"));
    // Flip every bit once: the checksums, sizes and rules must catch each.
    for (std::size_t i = 0; i < good.size(); ++i)
      for (int bit = 0; bit < 8; ++bit) {
        std::vector<std::uint8_t> bad = good;
        bad[i] ^= std::uint8_t(1u << bit);
        INFO("codec " << toString(codec) << " byte " << i << " bit " << bit);
        REQUIRE_THROWS_AS(decodeMessage(bad), DecodeError);
      }
  }
}

TEST_CASE("random garbage is rejected", "[transport][packet][malformed]") {
  std::mt19937 rng(1234);
  std::vector<std::uint8_t> good = sampleMessage(Codec::Lz4);
  for (int n = 0; n < 3000; ++n) {
    std::vector<std::uint8_t> bad = good;
    // Keep the header valid half the time so the record decoding is exercised too.
    std::size_t from = n % 2 ? kMessageHeaderBytes : 0;
    for (int k = 0; k < 1 + n % 5; ++k) bad[from + rng() % (bad.size() - from)] = std::uint8_t(rng());
    if (n % 3 == 0) bad.resize(rng() % bad.size());
    try {
      Message m = decodeMessage(bad);
      CHECK(bad == good);  // only an unchanged message may decode
    } catch (const DecodeError&) {
    }
  }
}

namespace {
// CRC32 (zlib's) continuing from `crc`, bitwise: small, and independent of the implementation
// under test.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) {
  std::uint32_t c = ~crc;
  for (std::uint8_t byte : bytes) {
    c ^= byte;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

void putU32(std::vector<std::uint8_t>& bytes, std::size_t offset, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes[offset + std::size_t(i)] = std::uint8_t(v >> (8 * i));
}

// A message whose header is rewritten (with a fresh checksum) to say something else.
std::vector<std::uint8_t> withHeader(std::vector<std::uint8_t> bytes, std::size_t offset,
                                     std::initializer_list<std::uint8_t> value) {
  std::copy(value.begin(), value.end(), bytes.begin() + std::ptrdiff_t(offset));
  putU32(bytes, 36, crc32({bytes.data(), 36}));
  return bytes;
}
}  // namespace

TEST_CASE("header fields are checked and named", "[transport][packet][malformed]") {
  const std::vector<std::uint8_t> good = sampleMessage(Codec::None);
  CHECK_NOTHROW(decodeMessage(withHeader(good, 0, {0x54, 0x43, 0x53, 0x54})));  // same magic: fine
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 0, {'N', 'O', 'P', 'E'})), Catch::Contains("magic"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 4, {1, 0})), Catch::Contains("version"));  // no fills yet
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 4, {2, 0})), Catch::Contains("version"));  // the older table
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 4, {3, 0})), Catch::Contains("version"));  // no fetch
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 4, {5, 0})), Catch::Contains("version"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 6, {9})), Catch::Contains("type"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 6, {4})), Catch::Contains("type"));
  CHECK(decodeMessage(withHeader(good, 6, {3})).header.type == MessageType::Fetched);
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 7, {0x80})), Catch::Contains("flags"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 24, {0, 0})), Catch::Contains("width"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 28, {9})), Catch::Contains("levels"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 30, {12, 0})), Catch::Contains("tile size"));
  // A record count that would need gigabytes is refused before anything is reserved.
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 32, {0xff, 0xff, 0xff, 0x7f})), Catch::Contains("record count"));
  CHECK_THROWS_WITH(decodeMessage(withHeader(good, 32, {6, 0, 0, 0})), Catch::Contains("record 5"));
  std::vector<std::uint8_t> badCrc = good;
  badCrc[36] ^= 1;
  CHECK_THROWS_WITH(decodeMessage(badCrc), Catch::Contains("checksum"));
  DecodeLimits tight;
  tight.maxMessageBytes = 64;
  CHECK_THROWS_WITH(decodeMessage(good, tight), Catch::Contains("limit"));
}

TEST_CASE("a fill record carries one pixel for a whole tile", "[transport][packet][fill]") {
  const Refinement ref = Refinement::fromLevels(4);
  for (PixelFormat format : {PixelFormat::Rgba8, PixelFormat::RgbaF32}) {
    const std::size_t bpp = bytesPerPixel(format);
    FakeTileLevel level(30, 20, ref, 1, 0, 1, 3);  // a tile-level beside the fills
    FakeTileLevel edge(30, 20, ref, 3, 2, 0, 4), full(30, 20, ref, 0, 0, 0, 5);
    const std::vector<std::uint8_t> edgePixel = packPixels(edge.t, format), fullPixel = packPixels(full.t, format);
    REQUIRE(edgePixel.size() == bpp);
    MessageBuilder b({format, Codec::Lz4, 3});
    b.begin(headerFor(30, 20, ref));
    b.add(1, 0, 1, std::uint32_t(level.t.pixelCount), packPixels(level.t, format));
    const std::size_t before = b.bytes();
    b.addFill(3, 2, 6 * 4, edgePixel);  // the partial corner tile: 6 × 4 pixels
    CHECK(b.bytes() == before + kRecordHeaderBytes + bpp);  // whatever the tile's size
    b.addFill(0, 0, 8 * 8, fullPixel);
    CHECK(b.rawPixelBytes() == (std::size_t(level.t.pixelCount) + 24 + 64) * bpp);
    const Message m = decodeMessage(b.finish());
    INFO("format " << int(format));
    REQUIRE(m.records.size() == 3);
    CHECK_FALSE(m.records[0].fill());
    CHECK(m.records[0].pixels == packPixels(level.t, format));
    const TileRecord& e = m.records[1];
    CHECK(e.fill());
    CHECK(e.codec == Codec::Fill);
    CHECK((e.tileX == 3 && e.tileY == 2 && e.level == 0));
    CHECK(e.pixelCount == 24u);
    CHECK(e.rawSize() == 24 * bpp);
    CHECK(e.pixels == edgePixel);
    CHECK(m.records[2].pixelCount == 64u);
    CHECK(m.records[2].pixels == fullPixel);
  }
  MessageBuilder b;
  b.begin(headerFor(30, 20, ref));
  CHECK_THROWS_AS(b.addFill(0, 0, 64, std::vector<std::uint8_t>(8)), std::invalid_argument);  // two pixels
  CHECK_THROWS_AS(MessageBuilder({PixelFormat::Rgba8, Codec::Fill, 3}), std::invalid_argument);
}

TEST_CASE("malformed fill records are rejected and named", "[transport][packet][fill][malformed]") {
  const Refinement ref = Refinement::fromLevels(4);
  MessageBuilder b({PixelFormat::Rgba8, Codec::None, 3});
  b.begin(headerFor(30, 20, ref));
  b.addFill(3, 2, 24, std::vector<std::uint8_t>{10, 20, 30, 255});
  const std::vector<std::uint8_t> good = b.finish();
  REQUIRE_NOTHROW(decodeMessage(good));
  constexpr std::size_t rec = kMessageHeaderBytes;
  // Rewrites one field of the record and its checksum, so that only the rule under test is broken.
  auto withField = [&](std::size_t offset, std::initializer_list<std::uint8_t> value,
                       std::vector<std::uint8_t> payload = {10, 20, 30, 255}) {
    std::vector<std::uint8_t> bytes(good.begin(), good.begin() + std::ptrdiff_t(rec + kRecordHeaderBytes));
    std::size_t at = rec + offset;  // element by element: GCC 12 misreads std::copy here (-Warray-bounds)
    for (std::uint8_t v : value) bytes.at(at++) = v;
    putU32(bytes, rec + 16, std::uint32_t(payload.size()));
    putU32(bytes, rec + 20, crc32(payload, crc32({bytes.data() + rec, 20})));
    bytes.insert(bytes.end(), payload.begin(), payload.end());
    return bytes;
  };
  CHECK_NOTHROW(decodeMessage(withField(0, {3, 0})));  // unchanged: fine
  CHECK_THROWS_WITH(decodeMessage(withField(4, {1})), Catch::Contains("record 0") && Catch::Contains("level 0"));
  // The pixel count is the tile's, not a level's: 24 for this 6 × 4 tile, not the 1 of its level 0.
  CHECK_THROWS_WITH(decodeMessage(withField(8, {1, 0, 0, 0}, {})), Catch::Contains("fill of this tile"));
  CHECK_THROWS_WITH(decodeMessage(withField(8, {64, 0, 0, 0})), Catch::Contains("pixel count 64 should be 24"));
  CHECK_THROWS_WITH(decodeMessage(withField(12, {4, 0, 0, 0})), Catch::Contains("raw size"));
  CHECK_THROWS_WITH(decodeMessage(withField(0, {3, 0}, {10, 20, 30, 255, 10, 20, 30, 255})),
                    Catch::Contains("not one pixel"));
  CHECK_THROWS_WITH(decodeMessage(withField(0, {3, 0}, {})), Catch::Contains("not one pixel"));
  CHECK_THROWS_WITH(decodeMessage(withField(6, {4})), Catch::Contains("codec 4 is unknown"));
  // The checksum covers the one pixel.
  std::vector<std::uint8_t> flipped = good;
  flipped.back() ^= 1;
  CHECK_THROWS_WITH(decodeMessage(flipped), Catch::Contains("checksum"));
}

TEST_CASE("a header announcing more than 8192 pixels a side is refused before anything is made",
          "[transport][packet][malformed][limits]") {
  // A 1 KB message could announce a 16384 x 16384 frame (1 GiB of RGBA8) and, trusted, make a
  // viewer allocate it. The one maximum is 8192 a side, for viewers as for the command line.
  const std::vector<std::uint8_t> good = sampleMessage(Codec::None);
  CHECK_THROWS_WITH(decodeHeader(withHeader(good, 24, {0x00, 0x40})), Catch::Contains("width/height"));  // 16384 wide
  CHECK_THROWS_WITH(decodeHeader(withHeader(good, 26, {0x01, 0x20})), Catch::Contains("width/height"));  // 8193 high
  CHECK(decodeHeader(withHeader(good, 24, {0x00, 0x20})).width == 8192);  // exactly the maximum: fine
}
