/// @file
/// Built-in volumes, so Tilecast runs with no data files at all.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast {

/// 3D Shepp–Logan head phantom (Kak & Slaney's ten ellipsoids) in HU: air −1000, skull ≈ +1000,
/// brain ≈ 20..40, i16 voxels, n³ voxels of (200/n) mm. Patient space (LPS), the head upright.
Volume makeSheppLogan(int n);
/// A radiotherapy dose in Gy for makeSheppLogan(n)'s head: `beams` coplanar beams (gantry angles
/// 360°/beams apart about the superior axis) of a 46 mm square field with a 3 mm penumbra (erf
/// edges), attenuated by e^(−0.005·depth/mm) from where each enters the head, crossing at an
/// isocentre 25 mm left, 15 mm anterior and 20 mm superior of the head's centre, which gets 60 Gy;
/// 0 outside the head. f32 on a grid of its own, 1.3× coarser than the head's and offset from its
/// voxels by 0.37 of a dose voxel, in the same patient space.
Volume makeHeadDose(int n, int beams = 7);
/// A homogeneous box: every voxel holds `value`.
Volume makeBox(std::array<std::int64_t, 3> dims, Vec3 spacingMm, double value, VoxelType type = VoxelType::F32);
/// A ball of `value` with radius `radiusFraction` of the half-size, in `background`.
Volume makeSphere(int n, double radiusFraction, double value, double background, VoxelType type = VoxelType::F32);
/// v(i, j, k) = offset + gradient · (i, j, k) (per voxel index), f32.
Volume makeRamp(std::array<std::int64_t, 3> dims, Vec3 spacingMm, Vec3 gradient, double offset);

/// By name: "shepp-logan", "head-dose" (makeHeadDose with 7 beams), "box", "slab" (n × n × n/8 box), "sphere", "ramp"; n is the size.
/// Throws std::invalid_argument for an unknown name (message lists the names) or n outside 1..1024.
Volume makePhantom(std::string_view name, int n);
std::vector<std::string> phantomNames();

}  // namespace tilecast
