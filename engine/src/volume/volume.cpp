#include "tilecast/volume.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <string>
#include <type_traits>
#include <utility>

#include "volume/volume_cache.hpp"

namespace tilecast {

std::size_t voxelBytes(VoxelType type) {
  switch (type) {
    case VoxelType::U8: return 1;
    case VoxelType::I16: return 2;
    case VoxelType::U16: return 2;
    case VoxelType::F32: return 4;
  }
  return 1;
}

std::string_view toString(VoxelType type) {
  switch (type) {
    case VoxelType::U8: return "u8";
    case VoxelType::I16: return "i16";
    case VoxelType::U16: return "u16";
    case VoxelType::F32: return "f32";
  }
  return "?";
}

Vec3 Grid::voxelFromWorld(Vec3 p) const {
  return worldFromVoxelLinear().inverse() * (p - originMm);
}

Bounds3 Grid::voxelBounds() const {
  return {{-0.5, -0.5, -0.5},
          {double(dims[0]) - 0.5, double(dims[1]) - 0.5, double(dims[2]) - 0.5}};
}

Vec3 Grid::centreMm() const { return worldFromVoxel(voxelBounds().centre()); }

double Grid::radiusMm() const {
  return 0.5 * length(hadamard(voxelBounds().extent(), spacingMm));
}

Vec3 Grid::upDirection() const {
  if (hasPatientSpace) return {0, 0, 1};  // superior
  return normalize(direction.column(2)) * -1.0;  // slice 0 at the top
}

Vec3 Grid::viewDirection() const {
  if (hasPatientSpace) return {0, 1, 0};  // from anterior towards posterior
  return normalize(direction.column(1));  // row 0 faces the camera
}

Volume::Volume(const Grid& grid, VoxelType type) : m_grid(grid), m_type(type) {
  for (int a = 0; a < 3; ++a) {
    if (grid.dims[a] <= 0) throw std::invalid_argument("volume dims must be positive");
    if (!(grid.spacingMm[a] > 0) || !std::isfinite(grid.spacingMm[a]))
      throw std::invalid_argument("volume spacing must be positive and finite");
  }
  if (std::abs(grid.direction.determinant()) < 1e-6)
    throw std::invalid_argument("volume direction matrix is singular");
  // Checked before voxelCount(), which would overflow int64 (2^21 a side wraps to 0 bytes), and
  // before the allocator is asked: it throws std::bad_alloc at best, AddressSanitizer aborts.
  constexpr std::uint64_t kMaxBytes = std::uint64_t{1} << 47;  // x86-64's user address space, 128 TiB
  std::uint64_t bytes = voxelBytes(type);
  for (int a = 0; a < 3; ++a) {
    if (std::uint64_t(grid.dims[a]) > kMaxBytes / bytes)
      throw std::invalid_argument("volume of " + std::to_string(grid.dims[0]) + "×" + std::to_string(grid.dims[1]) +
                                  "×" + std::to_string(grid.dims[2]) + " " + std::string(toString(type)) +
                                  " voxels is larger than the 128 TiB address space");
    bytes *= std::uint64_t(grid.dims[a]);
  }
  m_data.assign(std::size_t(bytes), std::byte{0});
}

void Volume::checkType(VoxelType t) const {
  if (t != m_type)
    throw std::logic_error("volume holds " + std::string(toString(m_type)) + " voxels, not " +
                           std::string(toString(t)));
}

namespace {
template <class T> double load(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return double(v);
}
template <class T> void store(std::byte* p, double v) {
  T t;
  if constexpr (std::is_integral_v<T>) {
    double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
    t = T(std::lround(std::clamp(v, lo, hi)));
  } else {
    t = T(v);
  }
  std::memcpy(p, &t, sizeof t);
}
}  // namespace

double Volume::value(std::int64_t i, std::int64_t j, std::int64_t k) const {
  const std::byte* p = m_data.data() + std::size_t(index(i, j, k)) * voxelBytes(m_type);
  switch (m_type) {
    case VoxelType::U8: return load<std::uint8_t>(p);
    case VoxelType::I16: return load<std::int16_t>(p);
    case VoxelType::U16: return load<std::uint16_t>(p);
    case VoxelType::F32: return load<float>(p);
  }
  return 0;
}

void Volume::setValue(std::int64_t i, std::int64_t j, std::int64_t k, double v) {
  m_cache.reset();
  std::byte* p = m_data.data() + std::size_t(index(i, j, k)) * voxelBytes(m_type);
  switch (m_type) {
    case VoxelType::U8: store<std::uint8_t>(p, v); break;
    case VoxelType::I16: store<std::int16_t>(p, v); break;
    case VoxelType::U16: store<std::uint16_t>(p, v); break;
    case VoxelType::F32: store<float>(p, v); break;
  }
}

namespace {
template <class T> ValueRange rangeOf(std::span<const T> v) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  T tlo = std::numeric_limits<T>::max(), thi = std::numeric_limits<T>::lowest();
  for (T x : v) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(x)) continue;
    }
    tlo = x < tlo ? x : tlo;
    thi = x > thi ? x : thi;
  }
  if (tlo <= thi) { lo = double(tlo); hi = double(thi); }
  else { lo = hi = 0; }  // no finite value at all
  return {lo, hi};
}
}  // namespace

void Volume::updateRange() {
  switch (m_type) {
    case VoxelType::U8: m_range = rangeOf(std::as_const(*this).voxels<std::uint8_t>()); break;
    case VoxelType::I16: m_range = rangeOf(std::as_const(*this).voxels<std::int16_t>()); break;
    case VoxelType::U16: m_range = rangeOf(std::as_const(*this).voxels<std::uint16_t>()); break;
    case VoxelType::F32: m_range = rangeOf(std::as_const(*this).voxels<float>()); break;
  }
}

}  // namespace tilecast
