#include "io/io_util.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

namespace tilecast::io {

namespace {

constexpr std::size_t kChunkBytes = std::size_t{4} << 20;
// zlib counts in uInt; stay well inside it.
constexpr std::uint64_t kMaxZlibStep = std::uint64_t{1} << 30;

void reportProgress(const LoadOptions& options, std::uint64_t done, std::uint64_t total) {
  if (options.progress && total > 0) options.progress(double(done) / double(total));
}

template <class From, class To>
void convertAll(std::span<const std::byte> src, std::span<std::byte> dst) {
  std::size_t n = src.size() / sizeof(From);
  for (std::size_t i = 0; i < n; ++i) {
    From v;
    std::memcpy(&v, src.data() + i * sizeof(From), sizeof v);
    To t = static_cast<To>(v);
    std::memcpy(dst.data() + i * sizeof(To), &t, sizeof t);
  }
}

template <class T, class Swap>
void swapAll(std::span<std::byte> data, Swap swap) {
  for (std::size_t i = 0; i + sizeof(T) <= data.size(); i += sizeof(T)) {
    T v;
    std::memcpy(&v, data.data() + i, sizeof v);
    v = swap(v);
    std::memcpy(data.data() + i, &v, sizeof v);
  }
}

}  // namespace

std::size_t elementBytes(ElementType type) {
  switch (type) {
    case ElementType::I8:
    case ElementType::U8: return 1;
    case ElementType::I16:
    case ElementType::U16: return 2;
    case ElementType::I32:
    case ElementType::U32:
    case ElementType::F32: return 4;
    case ElementType::I64:
    case ElementType::U64:
    case ElementType::F64: return 8;
  }
  return 1;
}

std::string_view toString(ElementType type) {
  switch (type) {
    case ElementType::I8: return "int8";
    case ElementType::U8: return "uint8";
    case ElementType::I16: return "int16";
    case ElementType::U16: return "uint16";
    case ElementType::I32: return "int32";
    case ElementType::U32: return "uint32";
    case ElementType::I64: return "int64";
    case ElementType::U64: return "uint64";
    case ElementType::F32: return "float";
    case ElementType::F64: return "double";
  }
  return "?";
}

VoxelType nativeTypeFor(ElementType type) {
  switch (type) {
    case ElementType::U8: return VoxelType::U8;
    case ElementType::I8:
    case ElementType::I16: return VoxelType::I16;
    case ElementType::U16: return VoxelType::U16;
    default: return VoxelType::F32;
  }
}

ElementType elementTypeFor(VoxelType type) {
  switch (type) {
    case VoxelType::U8: return ElementType::U8;
    case VoxelType::I16: return ElementType::I16;
    case VoxelType::U16: return ElementType::U16;
    case VoxelType::F32: return ElementType::F32;
  }
  return ElementType::U8;
}

void checkGrid(const Grid& grid, const fs::path& file, const FieldNames& fields) {
  static const char* kAxis[] = {"i", "j", "k"};
  for (int a = 0; a < 3; ++a) {
    if (grid.dims[a] <= 0)
      throw VolumeError(file, fields.sizes,
                        "size of axis " + std::string(kAxis[a]) + " is " + std::to_string(grid.dims[a]) +
                            ", must be positive");
    double s = grid.spacingMm[a];
    if (!std::isfinite(s) || !(s > 0))
      throw VolumeError(file, fields.spacings,
                        "spacing of axis " + std::string(kAxis[a]) + " is " + formatDouble(s) +
                            ", must be positive and finite");
    if (!std::isfinite(grid.originMm[a])) throw VolumeError(file, fields.origin, "origin is not finite");
  }
  double det = grid.direction.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-6)
    throw VolumeError(file, fields.directions,
                      "the axis directions are degenerate (determinant " + formatDouble(det) + ")");
}

std::uint64_t checkedMul(std::uint64_t a, std::uint64_t b, const fs::path& file, const std::string& field) {
  constexpr std::uint64_t kLimit = std::uint64_t(std::numeric_limits<std::int64_t>::max());
  if (a != 0 && b > kLimit / a)
    throw VolumeError(
        file, field,
        std::to_string(a) + " × " + std::to_string(b) + " overflows 64 bits; the sizes cannot be right");
  return a * b;
}

std::uint64_t fileSize(const fs::path& path, const fs::path& blame, const std::string& field) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw VolumeError(blame, field, "'" + path.string() + "' is a directory, not a data file");
  std::uint64_t size = fs::file_size(path, ec);
  if (ec) throw VolumeError(blame, field, "cannot open '" + path.string() + "': " + ec.message());
  return size;
}

std::string readPrefix(const fs::path& path, std::size_t maxBytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, "", "cannot open the file");
  std::string text(maxBytes, '\0');
  in.read(text.data(), std::streamsize(maxBytes));
  text.resize(std::size_t(in.gcount()));
  return text;
}

void readBytes(const PayloadSpec& spec, std::uint64_t offset, std::span<std::byte> out,
               const LoadOptions& options) {
  std::ifstream in(spec.dataFile, std::ios::binary);
  if (!in)
    throw VolumeError(spec.headerFile, spec.fields.dataFile, "cannot open '" + spec.dataFile.string() + "'");
  in.seekg(std::streamoff(offset));
  for (std::size_t done = 0; done < out.size();) {
    std::size_t n = std::min(kChunkBytes, out.size() - done);
    in.read(reinterpret_cast<char*>(out.data() + done), std::streamsize(n));
    if (std::size_t(in.gcount()) != n)
      throw VolumeError(spec.headerFile, spec.fields.sizes,
                        "'" + spec.dataFile.string() + "' ended after " +
                            std::to_string(done + std::size_t(in.gcount())) + " of " +
                            std::to_string(out.size()) + " payload bytes");
    done += n;
    reportProgress(options, done, out.size());
  }
}

void inflateInto(const PayloadSpec& spec, std::uint64_t offset, std::uint64_t compressedBytes,
                 std::uint64_t discardBytes, std::span<std::byte> out, const LoadOptions& options) {
  std::ifstream in(spec.dataFile, std::ios::binary);
  if (!in)
    throw VolumeError(spec.headerFile, spec.fields.dataFile, "cannot open '" + spec.dataFile.string() + "'");
  in.seekg(std::streamoff(offset));
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw VolumeError(spec.headerFile, "", "zlib failed to initialise");
  struct Ender {
    z_stream* z;
    ~Ender() { inflateEnd(z); }
  } ender{&zs};

  auto truncated = [&](std::uint64_t produced) {
    return VolumeError(spec.headerFile, spec.fields.sizes,
                       "compressed data in '" + spec.dataFile.string() + "' ended after " +
                           std::to_string(produced) + " of the " + std::to_string(out.size() + discardBytes) +
                           " bytes the header promises");
  };
  std::vector<unsigned char> input(kChunkBytes);
  std::vector<unsigned char> scratch(discardBytes > 0 ? std::size_t{64} << 10 : 0);
  std::uint64_t left = compressedBytes, produced = 0, discarded = 0, lastReport = 0;
  while (produced < out.size()) {
    if (zs.avail_in == 0) {
      if (left == 0) throw truncated(produced + discarded);
      std::size_t n = std::size_t(std::min<std::uint64_t>(input.size(), left));
      in.read(reinterpret_cast<char*>(input.data()), std::streamsize(n));
      if (std::size_t(in.gcount()) != n) throw truncated(produced + discarded);
      zs.next_in = input.data();
      zs.avail_in = static_cast<uInt>(n);
      left -= n;
    }
    bool discarding = discarded < discardBytes;
    std::uint64_t room = discarding ? std::min<std::uint64_t>(scratch.size(), discardBytes - discarded)
                                    : out.size() - produced;
    zs.next_out = discarding ? scratch.data() : reinterpret_cast<unsigned char*>(out.data() + produced);
    zs.avail_out = static_cast<uInt>(std::min(room, kMaxZlibStep));
    uInt before = zs.avail_out;
    int ret = inflate(&zs, Z_NO_FLUSH);
    std::uint64_t got = before - zs.avail_out;
    (discarding ? discarded : produced) += got;
    if (ret == Z_STREAM_END) {
      if (produced == out.size()) break;
      // gzip allows several members back to back; anything else after the end is missing data.
      if (zs.avail_in == 0 && left == 0) throw truncated(produced + discarded);
      inflateReset(&zs);
    } else if (ret == Z_BUF_ERROR) {
      if (zs.avail_in != 0 && got == 0)
        throw VolumeError(spec.headerFile, spec.fields.encoding,
                          "zlib made no progress in '" + spec.dataFile.string() + "'");
    } else if (ret != Z_OK) {
      throw VolumeError(spec.headerFile, spec.fields.encoding,
                        "corrupt compressed data in '" + spec.dataFile.string() +
                            "': " + (zs.msg ? zs.msg : "zlib error " + std::to_string(ret)));
    }
    if (produced - lastReport >= kChunkBytes) {
      lastReport = produced;
      reportProgress(options, produced, out.size());
    }
  }
  reportProgress(options, out.size(), out.size());
}

bool writeGzip(std::ostream& out, std::span<const std::byte> data, int level) {
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) return false;
  std::vector<unsigned char> buffer(std::size_t{1} << 20);
  std::size_t fed = 0;
  int ret = Z_OK;
  while (ret != Z_STREAM_END) {
    if (zs.avail_in == 0 && fed < data.size()) {
      std::size_t n = std::size_t(std::min<std::uint64_t>(data.size() - fed, kMaxZlibStep));
      zs.next_in = reinterpret_cast<unsigned char*>(const_cast<std::byte*>(data.data() + fed));
      zs.avail_in = static_cast<uInt>(n);
      fed += n;
    }
    zs.next_out = buffer.data();
    zs.avail_out = static_cast<uInt>(buffer.size());
    ret = deflate(&zs, fed == data.size() ? Z_FINISH : Z_NO_FLUSH);
    if (ret == Z_STREAM_ERROR) break;
    out.write(reinterpret_cast<const char*>(buffer.data()), std::streamsize(buffer.size() - zs.avail_out));
  }
  deflateEnd(&zs);
  return ret == Z_STREAM_END && bool(out);
}

bool hostIsBigEndian() { return std::endian::native == std::endian::big; }

void swapBytes(std::span<std::byte> data, std::size_t elementSize) {
  switch (elementSize) {
    case 2: swapAll<std::uint16_t>(data, [](std::uint16_t v) { return __builtin_bswap16(v); }); break;
    case 4: swapAll<std::uint32_t>(data, [](std::uint32_t v) { return __builtin_bswap32(v); }); break;
    case 8: swapAll<std::uint64_t>(data, [](std::uint64_t v) { return __builtin_bswap64(v); }); break;
    default: break;
  }
}

void convertToNative(std::span<const std::byte> src, ElementType type, std::span<std::byte> dst) {
  switch (type) {
    case ElementType::I8: convertAll<std::int8_t, std::int16_t>(src, dst); break;
    case ElementType::I32: convertAll<std::int32_t, float>(src, dst); break;
    case ElementType::U32: convertAll<std::uint32_t, float>(src, dst); break;
    case ElementType::I64: convertAll<std::int64_t, float>(src, dst); break;
    case ElementType::U64: convertAll<std::uint64_t, float>(src, dst); break;
    case ElementType::F64: convertAll<double, float>(src, dst); break;
    default: std::memcpy(dst.data(), src.data(), std::min(src.size(), dst.size())); break;
  }
}

std::string_view trim(std::string_view s) {
  auto isSpace = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
  };
  while (!s.empty() && isSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isSpace(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string> splitWhitespace(std::string_view s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    std::size_t start = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > start) out.emplace_back(s.substr(start, i - start));
  }
  return out;
}

std::string toLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool iequals(std::string_view a, std::string_view b) { return toLower(a) == toLower(b); }

std::int64_t parseInt(std::string_view token, const fs::path& file, const std::string& field) {
  std::string_view t = trim(token);
  if (t.size() > 1 && t.front() == '+') t.remove_prefix(1);
  std::int64_t v = 0;
  auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec == std::errc::result_out_of_range)
    throw VolumeError(file, field, "integer '" + std::string(token) + "' is out of range");
  if (t.empty() || ec != std::errc() || end != t.data() + t.size())
    throw VolumeError(file, field, "expected an integer, got '" + std::string(token) + "'");
  return v;
}

double parseDouble(std::string_view token, const fs::path& file, const std::string& field) {
  std::string_view t = trim(token);
  if (t.size() > 1 && t.front() == '+') t.remove_prefix(1);
  double v = 0;
  auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size())
    throw VolumeError(file, field, "expected a number, got '" + std::string(token) + "'");
  return v;
}

std::vector<double> parseDoubles(std::string_view value, std::size_t count, const fs::path& file,
                                 const std::string& field) {
  std::vector<std::string> tokens = splitWhitespace(value);
  if (tokens.size() != count)
    throw VolumeError(file, field,
                      "expected " + std::to_string(count) + " numbers, got '" + std::string(value) + "'");
  std::vector<double> out;
  for (const std::string& t : tokens) out.push_back(parseDouble(t, file, field));
  return out;
}

std::vector<std::int64_t> parseInts(std::string_view value, std::size_t count, const fs::path& file,
                                    const std::string& field) {
  std::vector<std::string> tokens = splitWhitespace(value);
  if (tokens.size() != count)
    throw VolumeError(file, field,
                      "expected " + std::to_string(count) + " integers, got '" + std::string(value) + "'");
  std::vector<std::int64_t> out;
  for (const std::string& t : tokens) out.push_back(parseInt(t, file, field));
  return out;
}

std::string formatDouble(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::to_string(v);
}

}  // namespace tilecast::io
