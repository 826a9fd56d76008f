#include "tilecast/transport/packet.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <libdeflate.h>
#include <lz4.h>
#include <zstd.h>

namespace tilecast::transport {

namespace {

void putU16(std::uint8_t* p, std::uint16_t v) {
  p[0] = std::uint8_t(v);
  p[1] = std::uint8_t(v >> 8);
}
void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = std::uint8_t(v >> (8 * i));
}
void putU64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = std::uint8_t(v >> (8 * i));
}
std::uint16_t getU16(const std::uint8_t* p) { return std::uint16_t(p[0] | (p[1] << 8)); }
std::uint32_t getU32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) | (std::uint32_t(p[3]) << 24);
}
std::uint64_t getU64(const std::uint8_t* p) { return std::uint64_t(getU32(p)) | (std::uint64_t(getU32(p + 4)) << 32); }

// A small edge tile's finer levels carry no new pixels, so a record's pixels may be empty, and an
// empty vector's data() may be null, which memcpy must not be given even for 0 bytes.
void copyBytes(std::uint8_t* to, const std::uint8_t* from, std::size_t n) {
  if (n > 0) std::memcpy(to, from, n);
}

// The zlib CRC-32 (docs/PROTOCOL.md), from libdeflate: carry-less multiplication where the CPU
// has it, 3–5 times as fast as zlib's table-driven crc32 on tile records (0.09 against 0.29–0.45
// ms a megabyte), and the largest cost of a viewer's frame with zlib's.
std::uint32_t crc(const std::uint8_t* data, std::size_t n, std::uint32_t start = 0) {
  return n > 0 ? libdeflate_crc32(start, data, n) : start;
}

[[noreturn]] void fail(const std::string& what) { throw DecodeError("tile message: " + what); }

std::uint8_t toByte(float v) {
  if (!(v > 0.f)) return 0;  // also NaN
  if (v >= 1.f) return 255;
  return std::uint8_t(std::lround(v * 255.f));
}

}  // namespace

std::size_t bytesPerPixel(PixelFormat format) { return format == PixelFormat::RgbaF32 ? 16 : 4; }

const char* toString(Codec codec) {
  switch (codec) {
    case Codec::None: return "none";
    case Codec::Lz4: return "lz4";
    case Codec::Zstd: return "zstd";
    case Codec::Fill: return "fill";
  }
  return "?";
}

Codec parseCodec(const std::string& name) {
  for (Codec c : {Codec::None, Codec::Lz4, Codec::Zstd})
    if (name == toString(c)) return c;
  throw std::invalid_argument("unknown codec '" + name + "' (known: none, lz4, zstd)");
}

std::vector<std::uint8_t> packPixels(const TileLevel& t, PixelFormat format) {
  std::vector<std::uint8_t> out(std::size_t(t.pixelCount) * bytesPerPixel(format));
  if (format == PixelFormat::Rgba8) {
    for (std::size_t i = 0; i < std::size_t(t.pixelCount) * 4; ++i) out[i] = toByte(t.rgba[i]);
  } else {
    for (std::size_t i = 0; i < std::size_t(t.pixelCount) * 4; ++i) {
      std::uint32_t bits;
      std::memcpy(&bits, &t.rgba[i], 4);
      putU32(out.data() + 4 * i, bits);
    }
  }
  return out;
}

MessageBuilder::MessageBuilder(EncodeOptions options) : m_options(options) {
  if (m_options.codec == Codec::Fill) throw std::invalid_argument("fill is a record kind, not a codec to encode with");
  if (m_options.codec == Codec::Zstd) {
    if (m_options.zstdLevel < 1 || m_options.zstdLevel > 19)
      throw std::invalid_argument("zstd level must be in 1..19, got " + std::to_string(m_options.zstdLevel));
    m_zstd = ZSTD_createCCtx();
    if (!m_zstd) throw std::bad_alloc();
  }
}

MessageBuilder::~MessageBuilder() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(m_zstd)); }

void MessageBuilder::begin(const MessageHeader& h) {
  m_buffer.assign(kMessageHeaderBytes, 0);
  std::uint8_t* p = m_buffer.data();
  putU32(p, kMagic);
  putU16(p + 4, kVersion);
  p[6] = std::uint8_t(h.type);
  p[7] = h.flags;
  putU64(p + 8, h.epoch);
  putU64(p + 16, h.sequence);
  putU16(p + 24, h.width);
  putU16(p + 26, h.height);
  p[28] = std::uint8_t(h.refinement.levels);
  putU16(p + 30, std::uint16_t(h.refinement.tileSize));
  m_records = 0;
  m_rawBytes = 0;
}

void MessageBuilder::add(std::uint16_t tileX, std::uint16_t tileY, std::uint8_t level, std::uint32_t pixelCount,
                         std::span<const std::uint8_t> pixels) {
  const std::size_t raw = pixels.size();
  Codec codec = m_options.codec;
  std::size_t payload = raw;
  const std::uint8_t* data = pixels.data();
  if (codec == Codec::Lz4) {
    m_scratch.resize(std::size_t(LZ4_compressBound(int(raw))));
    int n = LZ4_compress_default(reinterpret_cast<const char*>(pixels.data()), reinterpret_cast<char*>(m_scratch.data()),
                                 int(raw), int(m_scratch.size()));
    payload = n > 0 ? std::size_t(n) : raw;
  } else if (codec == Codec::Zstd) {
    m_scratch.resize(ZSTD_compressBound(raw));
    std::size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(m_zstd), m_scratch.data(), m_scratch.size(),
                                      pixels.data(), raw, m_options.zstdLevel);
    payload = ZSTD_isError(n) ? raw : n;
  }
  // Incompressible pixels (noise, tiny levels) travel raw: cheaper to decode, never larger.
  if (codec != Codec::None && payload < raw) {
    data = m_scratch.data();
  } else {
    codec = Codec::None;
    payload = raw;
  }
  appendRecord(tileX, tileY, level, codec, pixelCount, raw, {data, payload}, pixels);
}

void MessageBuilder::addFill(std::uint16_t tileX, std::uint16_t tileY, std::uint32_t tilePixels,
                             std::span<const std::uint8_t> pixel) {
  if (pixel.size() != bytesPerPixel(m_options.format))
    throw std::invalid_argument("MessageBuilder::addFill: the pixel must be one pixel of the message's format");
  // The checksum covers the one pixel: the tile it stands for is never spelled out.
  appendRecord(tileX, tileY, 0, Codec::Fill, tilePixels, std::size_t(tilePixels) * pixel.size(), pixel, pixel);
}

void MessageBuilder::appendRecord(std::uint16_t tileX, std::uint16_t tileY, std::uint8_t level, Codec codec,
                                  std::uint32_t pixelCount, std::size_t rawSize, std::span<const std::uint8_t> payload,
                                  std::span<const std::uint8_t> checked) {
  std::size_t at = m_buffer.size();
  m_buffer.resize(at + kRecordHeaderBytes + payload.size());
  std::uint8_t* p = m_buffer.data() + at;
  putU16(p, tileX);
  putU16(p + 2, tileY);
  p[4] = level;
  p[5] = std::uint8_t(m_options.format);
  p[6] = std::uint8_t(codec);
  p[7] = 0;
  putU32(p + 8, pixelCount);
  putU32(p + 12, std::uint32_t(rawSize));
  putU32(p + 16, std::uint32_t(payload.size()));
  // Covers the record's own fields too, so a flipped tile coordinate cannot pass for another tile.
  putU32(p + 20, crc(checked.data(), checked.size(), crc(p, 20)));
  copyBytes(p + kRecordHeaderBytes, payload.data(), payload.size());
  ++m_records;
  m_rawBytes += rawSize;
}

std::vector<std::uint8_t> MessageBuilder::finish(std::uint8_t flags) {
  if (m_buffer.size() < kMessageHeaderBytes) throw std::logic_error("MessageBuilder::finish() without begin()");
  std::uint8_t* p = m_buffer.data();
  p[7] = flags;
  putU32(p + 32, m_records);
  putU32(p + 36, crc(p, 36));
  std::vector<std::uint8_t> out;
  out.swap(m_buffer);
  m_records = 0;  // empty until the next begin()
  m_rawBytes = 0;
  return out;
}

MessageHeader decodeHeader(std::span<const std::uint8_t> bytes, const DecodeLimits& limits) {
  if (bytes.size() < kMessageHeaderBytes)
    fail("size: " + std::to_string(bytes.size()) + " bytes is shorter than the 40-byte header");
  if (bytes.size() > limits.maxMessageBytes)
    fail("size: " + std::to_string(bytes.size()) + " bytes exceeds the limit of " + std::to_string(limits.maxMessageBytes));
  const std::uint8_t* p = bytes.data();
  if (getU32(p) != kMagic) fail("magic: not a Tilecast tile message");
  if (getU16(p + 4) != kVersion)
    fail("version: " + std::to_string(getU16(p + 4)) + " is not supported (this decoder reads version " +
         std::to_string(kVersion) + ")");
  if (getU32(p + 36) != crc(p, 36)) fail("header checksum: mismatch");
  MessageHeader h;
  if (p[6] != std::uint8_t(MessageType::Tiles) && p[6] != std::uint8_t(MessageType::Snapshot) &&
      p[6] != std::uint8_t(MessageType::Fetched))
    fail("type: " + std::to_string(p[6]) + " is not 1 (tiles), 2 (snapshot) or 3 (fetched)");
  h.type = MessageType(p[6]);
  h.flags = p[7];
  if (h.flags & ~(kFlagFrameComplete | kFlagSnapshotEnd)) fail("flags: unknown bits set");
  h.epoch = getU64(p + 8);
  h.sequence = getU64(p + 16);
  h.width = getU16(p + 24);
  h.height = getU16(p + 26);
  if (h.width == 0 || h.height == 0 || h.width > limits.maxImageSide || h.height > limits.maxImageSide)
    fail("width/height: " + std::to_string(h.width) + "x" + std::to_string(h.height) + " is outside 1.." +
         std::to_string(limits.maxImageSide));
  if (p[29] != 0) fail("reserved byte 29: must be 0");
  h.refinement = {p[28], getU16(p + 30)};
  try {
    h.refinement.validate();
  } catch (const std::invalid_argument& e) {
    fail(std::string("levels/tile size: ") + e.what());
  }
  h.recordCount = getU32(p + 32);
  if (h.recordCount > limits.maxRecords)
    fail("record count: " + std::to_string(h.recordCount) + " exceeds the limit of " + std::to_string(limits.maxRecords));
  if (std::uint64_t(h.recordCount) * kRecordHeaderBytes > bytes.size() - kMessageHeaderBytes)
    fail("record count: " + std::to_string(h.recordCount) + " records cannot fit in " + std::to_string(bytes.size()) +
         " bytes");
  return h;
}

Message decodeMessage(std::span<const std::uint8_t> bytes, const DecodeLimits& limits) {
  Message m;
  m.header = decodeHeader(bytes, limits);
  const MessageHeader& h = m.header;
  const TileGrid tiles(h.width, h.height, h.refinement.tileSize);
  m.records.reserve(h.recordCount);  // bounded: recordCount × 24 ≤ message size
  std::size_t at = kMessageHeaderBytes;
  ZSTD_DCtx* zstd = nullptr;
  struct Free {
    ZSTD_DCtx*& ctx;
    ~Free() { ZSTD_freeDCtx(ctx); }
  } freeZstd{zstd};
  for (std::uint32_t r = 0; r < h.recordCount; ++r) {
    const std::string where = "record " + std::to_string(r) + ": ";
    if (bytes.size() - at < kRecordHeaderBytes) fail(where + "header runs past the end of the message");
    const std::uint8_t* p = bytes.data() + at;
    TileRecord rec;
    rec.tileX = getU16(p);
    rec.tileY = getU16(p + 2);
    rec.level = p[4];
    if (!tiles.contains(rec.tileX, rec.tileY))
      fail(where + "tile (" + std::to_string(rec.tileX) + "," + std::to_string(rec.tileY) + ") is outside the " +
           std::to_string(tiles.tilesX()) + "x" + std::to_string(tiles.tilesY()) + " tile grid");
    if (rec.level >= h.refinement.levels) fail(where + "level " + std::to_string(rec.level) + " is out of range");
    if (p[5] != std::uint8_t(PixelFormat::Rgba8) && p[5] != std::uint8_t(PixelFormat::RgbaF32))
      fail(where + "pixel format " + std::to_string(p[5]) + " is unknown");
    rec.format = PixelFormat(p[5]);
    if (p[6] > std::uint8_t(Codec::Fill)) fail(where + "codec " + std::to_string(p[6]) + " is unknown");
    rec.codec = Codec(p[6]);
    if (p[7] != 0) fail(where + "reserved byte: must be 0");
    if (rec.fill() && rec.level != 0) fail(where + "a fill record must be level 0, not " + std::to_string(rec.level));
    rec.pixelCount = getU32(p + 8);
    const TileRect tile = tiles.tile(rec.tileX, rec.tileY);
    // A fill stands for every pixel of the tile, a tile-level for the level's new ones.
    const std::uint32_t expected = std::uint32_t(rec.fill() ? tile.width * tile.height
                                                            : h.refinement.newPixels(tile.width, tile.height, rec.level));
    if (rec.pixelCount != expected)
      fail(where + "pixel count " + std::to_string(rec.pixelCount) + " should be " + std::to_string(expected) +
           (rec.fill() ? " for a fill of this tile" : " for this tile and level"));
    const std::uint32_t raw = getU32(p + 12), payload = getU32(p + 16), sum = getU32(p + 20);
    if (raw != rec.rawSize())
      fail(where + "raw size " + std::to_string(raw) + " does not match the pixel count and format");
    if (payload > bytes.size() - at - kRecordHeaderBytes) fail(where + "payload runs past the end of the message");
    const std::uint8_t* src = p + kRecordHeaderBytes;
    // Bounded by the tile size (at most 256² pixels × 16 bytes); a fill holds one pixel.
    rec.pixels.resize(rec.fill() ? bytesPerPixel(rec.format) : raw);
    switch (rec.codec) {
      case Codec::None:
        if (payload != raw) fail(where + "uncompressed payload size " + std::to_string(payload) + " != raw size");
        copyBytes(rec.pixels.data(), src, raw);
        break;
      case Codec::Lz4: {
        if (payload > std::uint32_t(LZ4_compressBound(int(raw)))) fail(where + "lz4 payload larger than its bound");
        int n = LZ4_decompress_safe(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(rec.pixels.data()),
                                    int(payload), int(raw));
        if (n < 0 || std::uint32_t(n) != raw) fail(where + "lz4 payload is corrupt or of the wrong size");
        break;
      }
      case Codec::Zstd: {
        unsigned long long content = ZSTD_getFrameContentSize(src, payload);
        if (content != raw) fail(where + "zstd frame does not declare the raw size");
        if (!zstd && !(zstd = ZSTD_createDCtx())) throw std::bad_alloc();
        std::size_t n = ZSTD_decompressDCtx(zstd, rec.pixels.data(), raw, src, payload);
        if (ZSTD_isError(n) || n != raw) fail(where + "zstd payload is corrupt or of the wrong size");
        break;
      }
      case Codec::Fill:
        if (payload != rec.pixels.size())
          fail(where + "fill payload size " + std::to_string(payload) + " is not one pixel (" +
               std::to_string(rec.pixels.size()) + " bytes)");
        copyBytes(rec.pixels.data(), src, payload);
        break;
    }
    if (crc(rec.pixels.data(), rec.pixels.size(), crc(p, 20)) != sum) fail(where + "record checksum mismatch");
    at += kRecordHeaderBytes + payload;
    m.records.push_back(std::move(rec));
  }
  if (at != bytes.size()) fail("size: " + std::to_string(bytes.size() - at) + " bytes after the last record");
  return m;
}

}  // namespace tilecast::transport
