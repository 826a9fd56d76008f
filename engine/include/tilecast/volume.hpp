/// @file
/// Scalar volumes on a regular grid, with voxels kept in their native type.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tilecast/geometry.hpp"

namespace tilecast {

class VolumeCache;

/// The native type of a volume's voxels.
enum class VoxelType : std::uint8_t { U8, I16, U16, F32 };

std::size_t voxelBytes(VoxelType type);
std::string_view toString(VoxelType type);  ///< "u8", "i16", "u16", "f32"

template <class T> constexpr VoxelType voxelTypeOf();
template <> constexpr VoxelType voxelTypeOf<std::uint8_t>() { return VoxelType::U8; }
template <> constexpr VoxelType voxelTypeOf<std::int16_t>() { return VoxelType::I16; }
template <> constexpr VoxelType voxelTypeOf<std::uint16_t>() { return VoxelType::U16; }
template <> constexpr VoxelType voxelTypeOf<float>() { return VoxelType::F32; }

/// A closed range of data values [lo, hi].
struct ValueRange {
  double lo = 0, hi = 0;
};

/// Geometry of a grid. Voxel (i, j, k) has its centre at
///   worldFromVoxel(i, j, k) = origin + direction * (spacing ⊙ (i, j, k)),
/// and occupies the cell [i-½, i+½] × [j-½, j+½] × [k-½, k+½] in index space.
struct Grid {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  Vec3 spacingMm{1, 1, 1};
  Vec3 originMm{0, 0, 0};
  Mat3 direction = Mat3::identity();  ///< orthonormal columns: world directions of i, j, k
  /// True when the file placed the grid in patient space (LPS: +x left, +y posterior,
  /// +z superior). Without it the volume is an image stack: slice 0 is drawn at the top.
  bool hasPatientSpace = false;

  std::int64_t voxelCount() const { return dims[0] * dims[1] * dims[2]; }
  Mat3 worldFromVoxelLinear() const { return direction * Mat3::diagonal(spacingMm); }
  Vec3 worldFromVoxel(Vec3 ijk) const { return originMm + worldFromVoxelLinear() * ijk; }
  Vec3 voxelFromWorld(Vec3 p) const;
  /// Index-space box of the whole volume: [-½, n-½] on each axis.
  Bounds3 voxelBounds() const;
  /// World-space centre and the radius of the bounding sphere of the volume.
  Vec3 centreMm() const;
  double radiusMm() const;
  /// The world direction that points up on screen and the one the default camera looks along.
  Vec3 upDirection() const;
  Vec3 viewDirection() const;
};

/// What a loader knew about a volume beyond its grid. Empty strings: not known (NRRD, raw, ...).
/// Never holds a patient's name or ID.
struct VolumeMetadata {
  std::string modality;             ///< DICOM Modality: "CT", "MR", "RTDOSE", ...
  std::string seriesUid;            ///< DICOM SeriesInstanceUID
  std::string frameOfReferenceUid;  ///< DICOM FrameOfReferenceUID: volumes that share it share LPS
  std::string units;                ///< of the voxel values after rescaling: "HU", "Gy", "RELATIVE", ...
  std::vector<std::string> notes;   ///< what the loader decided on the file's behalf, one sentence each
};

/// A scalar volume. Owns its voxels; copyable (deep copy) and movable.
/// Not synchronised: share a const Volume across threads, never mutate it while shared.
class Volume {
 public:
  Volume() = default;
  /// Zero-filled volume. Throws std::invalid_argument for non-positive dims or spacing, or over 128 TiB.
  Volume(const Grid& grid, VoxelType type);

  const Grid& grid() const { return m_grid; }
  Grid& grid() {
    m_cache.reset();
    return m_grid;
  }
  VoxelType type() const { return m_type; }
  bool empty() const { return m_data.empty(); }

  std::span<const std::byte> bytes() const { return m_data; }
  std::span<std::byte> bytes() {
    m_cache.reset();
    return m_data;
  }

  /// Typed access; throws std::logic_error if T is not the stored type.
  template <class T> std::span<const T> voxels() const {
    checkType(voxelTypeOf<T>());
    return {reinterpret_cast<const T*>(m_data.data()), m_data.size() / sizeof(T)};
  }
  template <class T> std::span<T> voxels() {
    checkType(voxelTypeOf<T>());
    m_cache.reset();
    return {reinterpret_cast<T*>(m_data.data()), m_data.size() / sizeof(T)};
  }

  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + m_grid.dims[0] * (j + m_grid.dims[1] * k);
  }
  /// Slow, convenient accessors (bounds are the caller's job).
  double value(std::int64_t i, std::int64_t j, std::int64_t k) const;
  void setValue(std::int64_t i, std::int64_t j, std::int64_t k, double v);  ///< clamps to the type

  /// Minimum and maximum of the finite voxel values; kept current by updateRange().
  ValueRange range() const { return m_range; }
  void updateRange();

  std::string name;  ///< where the volume came from, for messages
  VolumeMetadata metadata;  ///< what the loader knew beyond the grid (DICOM: modality, UIDs, units)

 private:
  /// The renderers' data derived from the voxels (macrocells, blocked copies), built once and
  /// shared by every frame. Any mutable access above drops it, so never mutate a volume while it
  /// is being rendered.
  friend class VolumeCache;
  void checkType(VoxelType t) const;

  Grid m_grid;
  VoxelType m_type = VoxelType::U8;
  std::vector<std::byte> m_data;
  ValueRange m_range;
  /// Copies share it: they hold the same voxels until one of them is mutated.
  mutable std::shared_ptr<VolumeCache> m_cache;
};

}  // namespace tilecast
