// Helpers shared by the volume readers and writers: checked sizes, strict number parsing,
// file and zlib streaming into preallocated buffers, and conversion of foreign element types.
// Every failure is a VolumeError naming the file and, where one is at fault, the header field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/volume.hpp"
#include "tilecast/volume_io.hpp"

namespace tilecast::io {

namespace fs = std::filesystem;

// Element types found in files; those without a native VoxelType are converted on load.
enum class ElementType : std::uint8_t { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

std::size_t elementBytes(ElementType type);
std::string_view toString(ElementType type);
// int8 widens to i16 so no value changes; wider integers and doubles become f32.
VoxelType nativeTypeFor(ElementType type);
ElementType elementTypeFor(VoxelType type);

enum class Encoding : std::uint8_t { Raw, Zlib, Ascii };  // Zlib reads both gzip and zlib streams

// Field names of the header at hand, so that shared checks can blame the right line.
struct FieldNames {
  std::string sizes = "sizes";
  std::string spacings = "spacings";
  std::string directions = "space directions";
  std::string origin = "space origin";
  std::string byteSkip = "byte skip";
  std::string lineSkip = "line skip";
  std::string dataFile = "data file";
  std::string type = "type";
  std::string encoding = "encoding";
  std::string compressedSize;  // empty: the compressed data runs to the end of the file
};

// Where a header says the voxels are and how they are stored.
struct PayloadSpec {
  fs::path headerFile;                // named in every error
  fs::path dataFile;                  // equals headerFile for attached data
  std::uint64_t dataStart = 0;        // first byte after an attached header
  std::uint64_t lineSkip = 0;         // lines to skip before byteSkip
  std::int64_t byteSkip = 0;          // -1: the payload is the last bytes of the file (raw only)
  bool skipDecoded = false;           // NRRD skips bytes of the decompressed stream, MetaImage of the file
  std::uint64_t compressedBytes = 0;  // 0: to the end of the file
  Encoding encoding = Encoding::Raw;
  ElementType element = ElementType::U8;
  bool bigEndian = false;
  FieldNames fields;
};

// Checks the grid and the payload against the file sizes and options.maxBytes, and only then
// allocates and reads. Sets the range and the name of the returned volume. Lives in raw.cpp.
Volume readPayload(const PayloadSpec& spec, const Grid& grid, const LoadOptions& options);

// Throws unless dims are positive, spacing positive and finite, and the direction invertible.
void checkGrid(const Grid& grid, const fs::path& file, const FieldNames& fields);

// a × b, or a VolumeError when the product does not fit in 63 bits (grids index with int64).
std::uint64_t checkedMul(std::uint64_t a, std::uint64_t b, const fs::path& file, const std::string& field);

std::uint64_t fileSize(const fs::path& path, const fs::path& blame, const std::string& field);
// Up to maxBytes from the start of the file, for headers.
std::string readPrefix(const fs::path& path, std::size_t maxBytes);
// Fills out from spec.dataFile at offset, reporting progress every few MB.
void readBytes(const PayloadSpec& spec, std::uint64_t offset, std::span<std::byte> out,
               const LoadOptions& options);
// Inflates the gzip or zlib stream of compressedBytes bytes at offset, drops the first
// discardBytes of its output and fills out exactly; truncated or corrupt data throw.
void inflateInto(const PayloadSpec& spec, std::uint64_t offset, std::uint64_t compressedBytes,
                 std::uint64_t discardBytes, std::span<std::byte> out, const LoadOptions& options);
// Appends data to out as one gzip member; false when zlib or the stream fails.
bool writeGzip(std::ostream& out, std::span<const std::byte> data, int level = 6);

bool hostIsBigEndian();
void swapBytes(std::span<std::byte> data, std::size_t elementSize);
void convertToNative(std::span<const std::byte> src, ElementType type, std::span<std::byte> dst);

std::string_view trim(std::string_view s);
std::vector<std::string> splitWhitespace(std::string_view s);
std::string toLower(std::string_view s);
bool iequals(std::string_view a, std::string_view b);

// Whole-token parses; anything else (trailing junk, empty, out of range) throws naming the field.
std::int64_t parseInt(std::string_view token, const fs::path& file, const std::string& field);
double parseDouble(std::string_view token, const fs::path& file, const std::string& field);
std::vector<double> parseDoubles(std::string_view value, std::size_t count, const fs::path& file,
                                 const std::string& field);
std::vector<std::int64_t> parseInts(std::string_view value, std::size_t count, const fs::path& file,
                                    const std::string& field);
// Shortest text that parses back to the same double.
std::string formatDouble(double v);

}  // namespace tilecast::io
