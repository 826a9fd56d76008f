#include "io/rescale.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <new>

namespace tilecast::io {

namespace {

bool isInteger(double v) { return std::isfinite(v) && v == std::floor(v); }

bool isIntegerElement(ElementType t) { return t != ElementType::F32 && t != ElementType::F64; }

template <class T> T loadAt(const std::byte* base, std::size_t i) {
  T v;
  std::memcpy(&v, base + i * sizeof(T), sizeof v);
  return v;
}

// f(T{}) with T the C++ type of an element type.
template <class F> decltype(auto) withElementType(ElementType type, F&& f) {
  switch (type) {
    case ElementType::I8: return f(std::int8_t{});
    case ElementType::U8: return f(std::uint8_t{});
    case ElementType::I16: return f(std::int16_t{});
    case ElementType::U16: return f(std::uint16_t{});
    case ElementType::I32: return f(std::int32_t{});
    case ElementType::U32: return f(std::uint32_t{});
    case ElementType::I64: return f(std::int64_t{});
    case ElementType::U64: return f(std::uint64_t{});
    case ElementType::F32: return f(float{});
    case ElementType::F64: break;
  }
  return f(double{});
}

const Rescale& rescaleOf(std::span<const Rescale> perSlice, std::int64_t k) {
  return perSlice.size() == 1 ? perSlice[0] : perSlice[std::size_t(k)];
}

// Whether every rescaled value is an integer in int16's range, from each slice's stored extremes.
bool fitsInt16(std::span<const std::byte> stored, ElementType type, const Grid& grid,
               std::span<const Rescale> perSlice) {
  if (!isIntegerElement(type)) return false;
  for (const Rescale& r : perSlice)
    if (!isInteger(r.slope) || !isInteger(r.intercept)) return false;
  std::size_t sliceCount = std::size_t(grid.dims[0] * grid.dims[1]);
  return withElementType(type, [&](auto tag) {
    using T = decltype(tag);
    for (std::int64_t k = 0; k < grid.dims[2]; ++k) {
      const std::byte* base = stored.data() + std::size_t(k) * sliceCount * sizeof(T);
      T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
      for (std::size_t i = 0; i < sliceCount; ++i) {
        T v = loadAt<T>(base, i);
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
      }
      const Rescale& r = rescaleOf(perSlice, k);
      double a = r.slope * double(lo) + r.intercept, b = r.slope * double(hi) + r.intercept;
      if (std::min(a, b) < -32768.0 || std::max(a, b) > 32767.0) return false;
    }
    return true;
  });
}

template <class Out>
void applyRescale(std::span<const std::byte> stored, ElementType type, const Grid& grid,
                  std::span<const Rescale> perSlice, std::span<Out> out) {
  std::size_t sliceCount = std::size_t(grid.dims[0] * grid.dims[1]);
  withElementType(type, [&](auto tag) {
    using T = decltype(tag);
    for (std::int64_t k = 0; k < grid.dims[2]; ++k) {
      const Rescale& r = rescaleOf(perSlice, k);
      std::size_t first = std::size_t(k) * sliceCount;
      for (std::size_t i = first; i < first + sliceCount; ++i) {
        double v = r.slope * double(loadAt<T>(stored.data(), i)) + r.intercept;
        out[i] = static_cast<Out>(std::is_integral_v<Out> ? std::round(v) : v);
      }
    }
    return 0;
  });
}

}  // namespace

std::uint64_t checkAllocation(std::uint64_t count, std::size_t bytesEach, const LoadOptions& options,
                              const fs::path& blame, const std::string& field, const std::string& what) {
  std::uint64_t bytes = checkedMul(count, bytesEach, blame, field);
  if (bytes > options.maxBytes)
    throw VolumeError(blame, field,
                      what + " need " + std::to_string(bytes) + " bytes, more than the limit of " +
                          std::to_string(options.maxBytes));
  return bytes;
}

Volume rescaledVolume(std::span<const std::byte> stored, ElementType type, const Grid& grid,
                      std::span<const Rescale> perSlice, const LoadOptions& options, const fs::path& blame) {
  bool identity = true;
  for (const Rescale& r : perSlice) identity = identity && r.identity();
  VoxelType target = identity                                     ? nativeTypeFor(type)
                     : fitsInt16(stored, type, grid, perSlice) ? VoxelType::I16
                                                                  : VoxelType::F32;
  std::uint64_t count = std::uint64_t(grid.voxelCount());
  checkAllocation(count, voxelBytes(target), options, blame, "", "the rescaled voxels");
  Volume volume;
  try {
    volume = Volume(grid, target);
  } catch (const std::bad_alloc&) {
    throw VolumeError(blame, "", "out of memory for " + std::to_string(count) + " voxels");
  }
  if (identity) {
    convertToNative(stored, type, volume.bytes());
  } else if (target == VoxelType::I16) {
    applyRescale(stored, type, grid, perSlice, volume.voxels<std::int16_t>());
  } else {
    applyRescale(stored, type, grid, perSlice, volume.voxels<float>());
  }
  volume.updateRange();
  return volume;
}

}  // namespace tilecast::io
