/// @file
/// The wire format of tile packets (docs/PROTOCOL.md is the specification; this is its codec).
///
/// A message carries one or more tile-levels of one frame: a 40-byte message header, then per
/// tile-level a 24-byte record header and its (possibly compressed) pixels. All integers are little
/// endian. Decoding treats every byte as hostile: every size is checked against the header's own
/// promises and against DecodeLimits before anything is allocated or written.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "tilecast/parameters.hpp"
#include "tilecast/tile_sink.hpp"

namespace tilecast::transport {

inline constexpr std::uint32_t kMagic = 0x54534354;  ///< "TCST" as little-endian bytes
/// 4: the fetch request (tiles paced per viewer, MessageType::Fetched); 3: one parameter table,
/// unknown fields refused, CURVE; 2: fill records (Codec::Fill)
inline constexpr std::uint16_t kVersion = 4;
/// The fetch request's bounds: bytes of tiles per reply, and how long the server may hold a reply
/// while it has nothing new (docs/PROTOCOL.md).
inline constexpr std::size_t kMinFetchCredit = 1024, kMaxFetchCredit = 16u << 20;
inline constexpr double kMaxFetchWaitMs = 10000;
/// The probe request's largest padding: a client times it to estimate its link's rate.
inline constexpr std::size_t kMaxProbeBytes = 256 * 1024;
inline constexpr std::size_t kMessageHeaderBytes = 40;
inline constexpr std::size_t kRecordHeaderBytes = 24;

/// What a message carries.
enum class MessageType : std::uint8_t {
  Tiles = 1,     ///< tile-levels as they are rendered
  Snapshot = 2,  ///< the best level of tiles of the current frame, sent on request
  Fetched = 3,   ///< tile-levels a viewer lacks, coarse first, in reply to its fetch request
};

/// How a record's pixels are stored.
enum class PixelFormat : std::uint8_t {
  Rgba8 = 1,     ///< 4 bytes a pixel, round(clamp(c, 0, 1) · 255): what a PNG of the frame holds
  RgbaF32 = 2,   ///< 16 bytes a pixel, IEEE floats: the engine's exact values
};

/// How a record's payload holds its pixels. Fill is not a compression a sender chooses: it marks an
/// empty tile, whose every pixel at every level is the one pixel of the payload.
enum class Codec : std::uint8_t { None = 0, Lz4 = 1, Zstd = 2, Fill = 3 };

std::size_t bytesPerPixel(PixelFormat format);
const char* toString(Codec codec);
/// "none", "lz4", "zstd" (the codecs to encode with); throws std::invalid_argument for others.
Codec parseCodec(const std::string& name);

/// The frame a message belongs to, and where it stands in the publisher's stream.
struct MessageHeader {
  MessageType type = MessageType::Tiles;
  std::uint8_t flags = 0;            ///< kFlag* bits
  std::uint64_t epoch = 0;
  std::uint64_t sequence = 0;        ///< +1 per message on the tile stream; snapshots carry the
                                     /// sequence of the last stream message they include
  std::uint16_t width = 0, height = 0;
  Refinement refinement;
  std::uint32_t recordCount = 0;
};
inline constexpr std::uint8_t kFlagFrameComplete = 1;  ///< the frame's last tile-level is in here
inline constexpr std::uint8_t kFlagSnapshotEnd = 2;    ///< the last message of a snapshot

/// One tile-level on the wire, decoded: pixels in the level's lattice order (see refinement.hpp).
/// A fill (codec Fill) stands for the whole tile instead: level 0, pixelCount = the tile's
/// width × height, and `pixels` holds the one pixel that all of them equal.
struct TileRecord {
  std::uint16_t tileX = 0, tileY = 0;
  std::uint8_t level = 0;
  PixelFormat format = PixelFormat::Rgba8;
  Codec codec = Codec::None;
  std::uint32_t pixelCount = 0;
  std::vector<std::uint8_t> pixels;  ///< pixelCount × bytesPerPixel(format), decompressed (a fill: 1 pixel)

  bool fill() const { return codec == Codec::Fill; }
  /// The record's rawSize: the bytes of the pixels it stands for.
  std::size_t rawSize() const { return std::size_t(pixelCount) * bytesPerPixel(format); }
};

/// A decoded message: its header and every record.
struct Message {
  MessageHeader header;
  std::vector<TileRecord> records;
};

/// How a MessageBuilder encodes pixels.
struct EncodeOptions {
  PixelFormat format = PixelFormat::Rgba8;
  Codec codec = Codec::Lz4;
  int zstdLevel = 3;  ///< 1..19
};

/// Converts a tile-level's float RGBA to the wire format (no compression yet).
std::vector<std::uint8_t> packPixels(const TileLevel& tileLevel, PixelFormat format);

/// Builds messages. Not thread-safe: one builder per sending thread.
class MessageBuilder {
 public:
  explicit MessageBuilder(EncodeOptions options = {});
  ~MessageBuilder();
  MessageBuilder(const MessageBuilder&) = delete;
  MessageBuilder& operator=(const MessageBuilder&) = delete;

  /// Starts a message; previous content is discarded.
  void begin(const MessageHeader& header);
  /// Appends a record; `pixels` are packed pixels (packPixels) of `pixelCount` pixels.
  void add(std::uint16_t tileX, std::uint16_t tileY, std::uint8_t level, std::uint32_t pixelCount,
           std::span<const std::uint8_t> pixels);
  /// Appends a fill record: every one of the tile's tilePixels pixels (its width × height) is
  /// `pixel`, one packed pixel. Throws std::invalid_argument if `pixel` is not one pixel.
  void addFill(std::uint16_t tileX, std::uint16_t tileY, std::uint32_t tilePixels, std::span<const std::uint8_t> pixel);
  std::size_t bytes() const { return m_buffer.size(); }
  std::uint32_t records() const { return m_records; }
  std::size_t rawPixelBytes() const { return m_rawBytes; }  ///< the records' rawSize, summed
  /// Patches the record count and flags into the header and hands the bytes over; the builder is
  /// then empty until the next begin().
  std::vector<std::uint8_t> finish(std::uint8_t flags = 0);

 private:
  EncodeOptions m_options;
  std::vector<std::uint8_t> m_buffer;
  std::vector<std::uint8_t> m_scratch;
  std::uint32_t m_records = 0;
  std::size_t m_rawBytes = 0;
  void* m_zstd = nullptr;  ///< ZSTD_CCtx, reused across records (no zstd type in this header)

  /// Writes a record header and its payload; `checked` are the bytes recordCrc covers after the
  /// header's first 20.
  void appendRecord(std::uint16_t tileX, std::uint16_t tileY, std::uint8_t level, Codec codec,
                    std::uint32_t pixelCount, std::size_t rawSize, std::span<const std::uint8_t> payload,
                    std::span<const std::uint8_t> checked);
};

/// What a decoder accepts; anything beyond is rejected before allocation.
struct DecodeLimits {
  std::size_t maxMessageBytes = 64u << 20;
  std::uint32_t maxRecords = 1u << 16;
  int maxImageSide = kMaxImageSide;  ///< the one maximum (parameters.hpp)
};

class DecodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses and validates just the message header. Throws DecodeError naming the field.
MessageHeader decodeHeader(std::span<const std::uint8_t> bytes, const DecodeLimits& limits = {});
/// Parses, validates, decompresses and checksums the whole message. Throws DecodeError naming the
/// field (and the record index) that is wrong; a message is accepted whole or not at all.
Message decodeMessage(std::span<const std::uint8_t> bytes, const DecodeLimits& limits = {});

}  // namespace tilecast::transport
