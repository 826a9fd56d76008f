// Reading voxel payloads: headerless raw files, and the shared reader that the NRRD and
// MetaImage loaders call once they have parsed their headers.
#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>

#include "io/io_util.hpp"

namespace tilecast::io {

namespace {

// zlib's deflate expands at most 1032:1, so a header promising more than this is lying; the
// slack covers gzip headers and tiny inputs.
constexpr std::uint64_t kMaxInflateRatio = 1032;
constexpr std::uint64_t kInflateSlack = std::uint64_t{64} << 10;

std::string describe(const Grid& grid, ElementType type, std::uint64_t bytes) {
  return std::to_string(grid.dims[0]) + "×" + std::to_string(grid.dims[1]) + "×" +
         std::to_string(grid.dims[2]) + " " + std::string(toString(type)) + " voxels (" +
         std::to_string(bytes) + " bytes)";
}

// Position just after the first `lines` line breaks from `start`.
std::uint64_t skipLines(const PayloadSpec& spec, std::uint64_t start, std::uint64_t size) {
  std::ifstream in(spec.dataFile, std::ios::binary);
  in.seekg(std::streamoff(start));
  std::vector<char> buffer(std::size_t{1} << 16);
  std::uint64_t pos = start, found = 0;
  while (found < spec.lineSkip && pos < size && in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    std::size_t n = std::size_t(in.gcount());
    for (std::size_t i = 0; i < n && found < spec.lineSkip; ++i, ++pos)
      if (buffer[i] == '\n') ++found;
    if (n == 0) break;
  }
  if (found < spec.lineSkip)
    throw VolumeError(spec.headerFile, spec.fields.lineSkip,
                      "'" + spec.dataFile.string() + "' has only " + std::to_string(found) +
                          " lines, cannot skip " + std::to_string(spec.lineSkip));
  return pos;
}

template <class T>
bool parseAs(std::string_view token, std::byte* out) {
  T v{};
  auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec != std::errc() || end != token.data() + token.size()) return false;
  std::memcpy(out, &v, sizeof v);
  return true;
}

bool parseElement(std::string_view token, ElementType type, std::byte* out) {
  if (token.size() > 1 && token.front() == '+') token.remove_prefix(1);
  switch (type) {
    case ElementType::I8: return parseAs<std::int8_t>(token, out);
    case ElementType::U8: return parseAs<std::uint8_t>(token, out);
    case ElementType::I16: return parseAs<std::int16_t>(token, out);
    case ElementType::U16: return parseAs<std::uint16_t>(token, out);
    case ElementType::I32: return parseAs<std::int32_t>(token, out);
    case ElementType::U32: return parseAs<std::uint32_t>(token, out);
    case ElementType::I64: return parseAs<std::int64_t>(token, out);
    case ElementType::U64: return parseAs<std::uint64_t>(token, out);
    case ElementType::F32: return parseAs<float>(token, out);
    case ElementType::F64: return parseAs<double>(token, out);
  }
  return false;
}

// Text values separated by white space or commas, read in chunks so that no buffer depends
// on the file size; a token cut by a chunk boundary is carried over.
void readAscii(const PayloadSpec& spec, std::uint64_t start, std::span<std::byte> out,
               const LoadOptions& options) {
  std::ifstream in(spec.dataFile, std::ios::binary);
  in.seekg(std::streamoff(start));
  std::size_t elem = elementBytes(spec.element), count = out.size() / elem, done = 0;
  std::vector<char> buffer(std::size_t{1} << 20);
  std::string token;
  auto isSeparator = [](char c) { return c == ',' || c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  auto flush = [&] {
    if (token.empty() || done == count) return;
    if (!parseElement(token, spec.element, out.data() + done * elem))
      throw VolumeError(spec.headerFile, spec.fields.type,
                        "value " + std::to_string(done) + " '" + token + "' is not a valid " +
                            std::string(toString(spec.element)));
    ++done;
    token.clear();
  };
  while (done < count && in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    std::size_t n = std::size_t(in.gcount());
    for (std::size_t i = 0; i < n && done < count; ++i) {
      if (isSeparator(buffer[i]))
        flush();
      else if (token.size() < 64)
        token.push_back(buffer[i]);
      else
        throw VolumeError(spec.headerFile, spec.fields.encoding, "a text value longer than 64 characters");
    }
    if (options.progress) options.progress(double(done) / double(count));
  }
  flush();
  if (done < count)
    throw VolumeError(spec.headerFile, spec.fields.sizes,
                      "'" + spec.dataFile.string() + "' holds only " + std::to_string(done) + " of the " +
                          std::to_string(count) + " text values the sizes need");
}

// Where the payload starts once the byte skip is applied, or a clear error.
std::uint64_t applySkip(const PayloadSpec& spec, std::uint64_t start, std::uint64_t size) {
  if (spec.byteSkip < 0)
    throw VolumeError(spec.headerFile, spec.fields.byteSkip,
                      std::to_string(spec.byteSkip) + " is only allowed for raw (uncompressed) data");
  std::uint64_t skip = std::uint64_t(spec.byteSkip);
  if (skip > size - start)
    throw VolumeError(spec.headerFile, spec.fields.byteSkip,
                      "skipping " + std::to_string(skip) + " bytes goes past the end of '" +
                          spec.dataFile.string() + "' (" + std::to_string(size - start) + " bytes left)");
  return start + skip;
}

}  // namespace

Volume readPayload(const PayloadSpec& spec, const Grid& grid, const LoadOptions& options) {
  const fs::path& header = spec.headerFile;
  const FieldNames& f = spec.fields;
  checkGrid(grid, header, f);
  std::uint64_t count =
      checkedMul(checkedMul(std::uint64_t(grid.dims[0]), std::uint64_t(grid.dims[1]), header, f.sizes),
                 std::uint64_t(grid.dims[2]), header, f.sizes);
  std::size_t elem = elementBytes(spec.element);
  VoxelType native = nativeTypeFor(spec.element);
  std::uint64_t payload = checkedMul(count, elem, header, f.sizes);
  std::uint64_t nativeBytes = checkedMul(count, voxelBytes(native), header, f.sizes);
  if (std::max(payload, nativeBytes) > options.maxBytes)
    throw VolumeError(header, f.sizes,
                      describe(grid, spec.element, payload) + " exceed the limit of " +
                          std::to_string(options.maxBytes) + " bytes");

  std::uint64_t size = fileSize(spec.dataFile, header, f.dataFile);
  std::uint64_t start = std::min(spec.dataStart, size);
  if (spec.lineSkip > 0) start = skipLines(spec, start, size);
  std::uint64_t discard = 0, compressed = 0;
  auto truncated = [&](std::uint64_t available) {
    return VolumeError(header, f.sizes,
                       "'" + spec.dataFile.string() + "' holds " + std::to_string(available) +
                           " bytes of data but the header describes " +
                           describe(grid, spec.element, payload));
  };
  if (spec.encoding == Encoding::Raw && spec.byteSkip == -1) {
    if (size - start < payload) throw truncated(size - start);
    start = size - payload;
  } else if (spec.encoding == Encoding::Raw) {
    start = applySkip(spec, start, size);
    if (size - start < payload) throw truncated(size - start);
  } else if (spec.encoding == Encoding::Ascii) {
    start = applySkip(spec, start, size);
    if (count > (size - start + 1) / 2) throw truncated(size - start);
  } else {
    if (spec.skipDecoded) {
      if (spec.byteSkip < 0) applySkip(spec, start, size);  // throws the message for -1
      discard = std::uint64_t(spec.byteSkip);
    } else {
      start = applySkip(spec, start, size);
    }
    compressed = spec.compressedBytes > 0 ? spec.compressedBytes : size - start;
    if (compressed > size - start)
      throw VolumeError(header, f.compressedSize,
                        std::to_string(compressed) + " compressed bytes do not fit in the " +
                            std::to_string(size - start) + " bytes left in '" + spec.dataFile.string() + "'");
    std::uint64_t bound =
        compressed > (std::numeric_limits<std::uint64_t>::max() - kInflateSlack) / kMaxInflateRatio
            ? std::numeric_limits<std::uint64_t>::max()
            : compressed * kMaxInflateRatio + kInflateSlack;
    if (payload > bound || discard > bound - payload)
      throw VolumeError(header, f.sizes,
                        std::to_string(compressed) + " compressed bytes in '" + spec.dataFile.string() +
                            "' cannot inflate to " + describe(grid, spec.element, payload));
  }

  Volume volume;
  std::vector<std::byte> foreign;
  try {
    volume = Volume(grid, native);
    if (elementTypeFor(native) != spec.element) foreign.resize(std::size_t(payload));
  } catch (const std::bad_alloc&) {
    throw VolumeError(header, f.sizes, "out of memory for " + describe(grid, spec.element, payload));
  } catch (const std::invalid_argument& e) {
    throw VolumeError(header, "", e.what());
  }
  std::span<std::byte> target = foreign.empty() ? volume.bytes() : std::span<std::byte>(foreign);
  switch (spec.encoding) {
    case Encoding::Raw: readBytes(spec, start, target, options); break;
    case Encoding::Zlib: inflateInto(spec, start, compressed, discard, target, options); break;
    case Encoding::Ascii: readAscii(spec, start, target, options); break;
  }
  if (spec.encoding != Encoding::Ascii && elem > 1 && spec.bigEndian != hostIsBigEndian())
    swapBytes(target, elem);
  if (!foreign.empty()) convertToNative(foreign, spec.element, volume.bytes());
  volume.updateRange();
  volume.name = header.string();
  if (options.progress) options.progress(1.0);
  return volume;
}

}  // namespace tilecast::io

namespace tilecast {

Volume loadRaw(const std::filesystem::path& path, const RawOptions& raw, const LoadOptions& options) {
  io::PayloadSpec spec;
  spec.headerFile = spec.dataFile = path;
  spec.fields.sizes = "dims";
  spec.fields.spacings = "spacingMm";
  spec.fields.origin = "originMm";
  spec.fields.byteSkip = "headerBytes";
  spec.fields.dataFile = "";
  spec.fields.type = "type";
  if (raw.headerBytes > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
    throw VolumeError(path, "headerBytes",
                      "header offset " + std::to_string(raw.headerBytes) + " is too large");
  spec.byteSkip = std::int64_t(raw.headerBytes);
  spec.element = io::elementTypeFor(raw.type);
  spec.bigEndian = raw.bigEndian;
  Grid grid;
  grid.dims = raw.dims;
  grid.spacingMm = raw.spacingMm;
  grid.originMm = raw.originMm;
  return io::readPayload(spec, grid, options);
}

}  // namespace tilecast
