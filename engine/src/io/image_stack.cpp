// Image stacks through OpenImageIO: the pages of one multi-page file, or one slice per file.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <type_traits>

#include "io/io_util.hpp"

namespace tilecast {

namespace {

struct Page {
  std::filesystem::path file;
  int subimage = 0;
};

struct PageFormat {
  int width = 0, height = 0, channels = 1;
  OIIO::TypeDesc::BASETYPE basetype = OIIO::TypeDesc::UINT8;
};

// OIIO rescales integer pixels when asked for another type, so each page is read in its own
// type and then converted like any other foreign element type.
io::ElementType elementTypeOf(OIIO::TypeDesc::BASETYPE t) {
  switch (t) {
    case OIIO::TypeDesc::UINT8: return io::ElementType::U8;
    case OIIO::TypeDesc::INT8: return io::ElementType::I8;
    case OIIO::TypeDesc::UINT16: return io::ElementType::U16;
    case OIIO::TypeDesc::INT16: return io::ElementType::I16;
    case OIIO::TypeDesc::UINT32: return io::ElementType::U32;
    case OIIO::TypeDesc::INT32: return io::ElementType::I32;
    case OIIO::TypeDesc::UINT64: return io::ElementType::U64;
    case OIIO::TypeDesc::INT64: return io::ElementType::I64;
    case OIIO::TypeDesc::DOUBLE: return io::ElementType::F64;
    default: return io::ElementType::F32;  // half, float: read as float
  }
}

OIIO::TypeDesc::BASETYPE readTypeOf(io::ElementType e, OIIO::TypeDesc::BASETYPE original) {
  return e == io::ElementType::F32 ? OIIO::TypeDesc::FLOAT : original;
}

// A PNG's chunks as libpng will read them: each declares its length, and libpng allocates what
// some chunks declare before it reads them (1.7 GB from a 251-byte file). Refuses a chunk that
// runs past the end of the file, or over the format's 2^31 − 1, before OpenImageIO sees the file.
void checkPngChunks(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char sig[8];
  if (!in.read(reinterpret_cast<char*>(sig), 8)) return;  // too short to be a PNG: the reader says so
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(sig, kPng, 8) != 0) return;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) return;
  std::uintmax_t at = 8;
  unsigned char head[8];
  while (at + 8 <= size && in.seekg(std::streamoff(at)) && in.read(reinterpret_cast<char*>(head), 8)) {
    const std::uint32_t length = std::uint32_t(head[0]) << 24 | std::uint32_t(head[1]) << 16 |
                                 std::uint32_t(head[2]) << 8 | std::uint32_t(head[3]);
    std::string type;
    for (int i = 4; i < 8; ++i) type += std::isprint(head[i]) ? char(head[i]) : '?';
    const std::uintmax_t remain = size - at - 8;
    if (length > 0x7fffffffu || std::uintmax_t(length) + 4 > remain)
      throw VolumeError(file, type + " chunk",
                        "declares " + std::to_string(length) + " bytes (at byte " + std::to_string(at) +
                            ") but only " + std::to_string(remain >= 4 ? remain - 4 : 0) +
                            " remain in the file: the file is corrupt or truncated");
    if (type == "IEND") return;
    at += 12 + std::uintmax_t(length);
  }
}

std::unique_ptr<OIIO::ImageInput> openImage(const std::filesystem::path& file) {
  checkPngChunks(file);
  // Alpha is no part of a voxel's value: read colours as stored, not multiplied by it (OIIO's
  // default for PNG, which would make a transparent pixel's value 0).
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(file.string(), &config);
  if (!in) throw VolumeError(file, "", "cannot read the image: " + OIIO::geterror());
  return in;
}

PageFormat formatOf(const std::filesystem::path& file, const OIIO::ImageSpec& spec) {
  if (spec.depth > 1) throw VolumeError(file, "", "volume images (depth > 1) are not supported");
  if (spec.nchannels < 1 || spec.width < 1 || spec.height < 1)
    throw VolumeError(file, "", "the image is empty");
  if (spec.nchannels > 4)
    throw VolumeError(file, "", "the image has " + std::to_string(spec.nchannels) +
                                    " channels; a slice is grey, grey and alpha, RGB or RGBA");
  return {spec.width, spec.height, spec.nchannels, OIIO::TypeDesc::BASETYPE(spec.format.basetype)};
}

void checkSame(const PageFormat& first, const PageFormat& page, const Page& where, const Page& reference) {
  std::string which =
      where.file.string() + (where.subimage > 0 ? " page " + std::to_string(where.subimage) : "");
  if (page.width != first.width || page.height != first.height)
    throw VolumeError(where.file, "",
                      which + " is " + std::to_string(page.width) + "×" + std::to_string(page.height) +
                          " but " + reference.file.string() + " is " + std::to_string(first.width) + "×" +
                          std::to_string(first.height) + "; all slices must have the same size");
  if (elementTypeOf(page.basetype) != elementTypeOf(first.basetype))
    throw VolumeError(where.file, "", which + " has another pixel type than " + reference.file.string());
  if (page.channels != first.channels)
    throw VolumeError(where.file, "",
                      which + " has " + std::to_string(page.channels) + " channels but " + reference.file.string() +
                          " has " + std::to_string(first.channels) + "; all slices must be alike");
}

// A volume holds one value per voxel. Colour slices (3 or more channels) become their luminance,
// Rec. 709's 0.2126 R + 0.7152 G + 0.0722 B, in the slices' own type; a grey channel with alpha
// keeps the grey. Alpha is never a voxel value. Each choice is said in the volume's notes.
template <class T>
void luminanceOf(const std::byte* src, int channels, std::size_t pixels, std::byte* dst) {
  for (std::size_t i = 0; i < pixels; ++i) {
    T c[3];
    std::memcpy(c, src + i * std::size_t(channels) * sizeof(T), sizeof(T) * std::size_t(std::min(channels, 3)));
    double v = channels >= 3 ? 0.2126 * double(c[0]) + 0.7152 * double(c[1]) + 0.0722 * double(c[2]) : double(c[0]);
    if constexpr (std::is_integral_v<T>) {
      v = std::clamp(std::round(v), double(std::numeric_limits<T>::lowest()), double(std::numeric_limits<T>::max()));
    }
    const T out = T(v);
    std::memcpy(dst + i * sizeof(T), &out, sizeof(T));
  }
}

void toOneChannel(const std::byte* src, int channels, io::ElementType e, std::size_t pixels, std::byte* dst) {
  switch (e) {
    case io::ElementType::I8: return luminanceOf<std::int8_t>(src, channels, pixels, dst);
    case io::ElementType::U8: return luminanceOf<std::uint8_t>(src, channels, pixels, dst);
    case io::ElementType::I16: return luminanceOf<std::int16_t>(src, channels, pixels, dst);
    case io::ElementType::U16: return luminanceOf<std::uint16_t>(src, channels, pixels, dst);
    case io::ElementType::I32: return luminanceOf<std::int32_t>(src, channels, pixels, dst);
    case io::ElementType::U32: return luminanceOf<std::uint32_t>(src, channels, pixels, dst);
    case io::ElementType::I64: return luminanceOf<std::int64_t>(src, channels, pixels, dst);
    case io::ElementType::U64: return luminanceOf<std::uint64_t>(src, channels, pixels, dst);
    case io::ElementType::F32: return luminanceOf<float>(src, channels, pixels, dst);
    case io::ElementType::F64: return luminanceOf<double>(src, channels, pixels, dst);
  }
}

std::string channelNote(int channels) {
  if (channels >= 3)
    return "the slices have " + std::to_string(channels) +
           " channels (colour): loaded as luminance, 0.2126 R + 0.7152 G + 0.0722 B (Rec. 709)" +
           (channels > 3 ? ", the rest ignored" : "");
  return "the slices have 2 channels: loaded the first (grey), the second (alpha) ignored";
}

// Every page, its size and type checked against the first, without reading any pixels.
std::vector<Page> listPages(const std::vector<std::filesystem::path>& files, PageFormat& format) {
  std::vector<Page> pages;
  if (files.size() == 1) {
    auto in = openImage(files[0]);
    format = formatOf(files[0], in->spec());
    for (int s = 0; in->seek_subimage(s, 0); ++s) {
      pages.push_back({files[0], s});
      checkSame(format, formatOf(files[0], in->spec()), pages.back(), pages.front());
    }
    return pages;
  }
  for (const auto& file : files) {
    auto in = openImage(file);
    PageFormat f = formatOf(file, in->spec());
    if (pages.empty()) format = f;
    pages.push_back({file, 0});
    checkSame(format, f, pages.back(), pages.front());
  }
  return pages;
}

}  // namespace

Volume loadImageStack(const std::vector<std::filesystem::path>& files, const LoadOptions& options) {
  if (files.empty()) throw VolumeError({}, "", "no image files given for the stack");
  try {
    PageFormat format;
    std::vector<Page> pages = listPages(files, format);
    io::ElementType element = elementTypeOf(format.basetype);
    VoxelType native = io::nativeTypeFor(element);
    Grid grid;
    grid.dims = {format.width, format.height, std::int64_t(pages.size())};
    std::uint64_t sliceVoxels =
        io::checkedMul(std::uint64_t(format.width), std::uint64_t(format.height), files[0], "");
    std::uint64_t count = io::checkedMul(sliceVoxels, pages.size(), files[0], "");
    std::uint64_t bytes =
        io::checkedMul(count, std::max(io::elementBytes(element), voxelBytes(native)), files[0], "");
    if (bytes > options.maxBytes)
      throw VolumeError(files[0], "",
                        "the stack needs " + std::to_string(bytes) + " bytes, more than the limit of " +
                            std::to_string(options.maxBytes));

    Volume volume(grid, native);
    const int channels = format.channels;
    bool convert = io::elementTypeFor(native) != element;
    std::vector<std::byte> slice(convert ? std::size_t(sliceVoxels * io::elementBytes(element)) : 0);
    // Several channels (at most four) are read a slice at a time, then reduced to one.
    std::vector<std::byte> page(channels > 1 ? std::size_t(sliceVoxels * io::elementBytes(element)) * std::size_t(channels) : 0);
    if (channels > 1) volume.metadata.notes.push_back(channelNote(channels));
    std::size_t nativeSlice = std::size_t(sliceVoxels) * voxelBytes(native);
    std::unique_ptr<OIIO::ImageInput> in;
    for (std::size_t k = 0; k < pages.size(); ++k) {
      const Page& where = pages[k];
      if (!in || where.file != pages[k - 1].file) in = openImage(where.file);
      std::span<std::byte> dst = volume.bytes().subspan(k * nativeSlice, nativeSlice);
      std::byte* target = convert ? slice.data() : dst.data();
      if (!in->read_image(where.subimage, 0, 0, channels, OIIO::TypeDesc(readTypeOf(element, format.basetype)),
                          channels > 1 ? page.data() : target))
        throw VolumeError(where.file, "",
                          "reading page " + std::to_string(where.subimage) + " failed: " + in->geterror());
      if (channels > 1) toOneChannel(page.data(), channels, element, std::size_t(sliceVoxels), target);
      if (convert) io::convertToNative(slice, element, dst);
      if (options.progress) options.progress(double(k + 1) / double(pages.size()));
    }
    volume.updateRange();
    volume.name = files[0].string();
    return volume;
  } catch (const VolumeError&) {
    throw;
  } catch (const std::exception& e) {
    throw VolumeError(files[0], "", e.what());
  }
}

}  // namespace tilecast
