/// @file
/// Dose-volume histograms: per-structure dose statistics (Dx, Vx, D0.1cc) and cumulative curves.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tilecast/scene.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

/// How a structure volume encodes its structures.
enum class StructureEncoding : std::uint8_t {
  Bitmask,  ///< bit i of a voxel set: inside structure i (u8 or u16; a rasterised RTSTRUCT)
  Labels,   ///< value v > 0: inside structure v (one structure per voxel)
};

struct StructureMasks {
  StructureEncoding encoding = StructureEncoding::Bitmask;
  /// Bitmask: names[i] names bit i. Labels: names[i] names label i + 1. Structures without a name
  /// are called "bit i" / "label v" and reported only when some voxel holds them; named ones are
  /// always reported, empty or not.
  std::vector<std::string> names;
};

struct DvhOptions {
  std::vector<double> vGy;  ///< V_x thresholds to report, in Gy
};

/// V_x: the share of the structure receiving at least x Gy.
struct DoseThreshold {
  double doseGy = 0;
  double percent = 0;
  double cc = 0;
};

/// Statistics of one structure's voxel doses. Voxels count whole. Dx is the dose at the
/// (100 − x)th percentile of the voxel doses, linearly interpolated at rank p/100·(n − 1) (numpy's
/// default percentile); D0.1cc follows the OpenKBP challenge: the percentile
/// 100 − 100·max(1, round(100 mm³ / voxel volume)) / n, clamped to 0. With no voxels every
/// dose is NaN.
struct StructureDvh {
  std::string name;
  std::int64_t voxels = 0;
  double volumeCc = 0;
  double minGy = 0, meanGy = 0, maxGy = 0;
  double d99Gy = 0, d98Gy = 0, d95Gy = 0, d50Gy = 0, d2Gy = 0, d1Gy = 0, d01ccGy = 0;
  std::vector<DoseThreshold> v;        ///< one per DvhOptions::vGy, in that order
  std::int64_t voxelsOutsideDose = 0;  ///< centres outside the dose grid's cells: counted as 0 Gy
  std::vector<double> sortedDosesGy;   ///< the voxel doses, ascending, for curves
};

/// The DVH of every structure. When the two grids are the same (dims, spacing, origin and
/// direction within 1e-6) each voxel reads its own dose; otherwise the dose is sampled trilinearly
/// at the structure voxel's centre in world coordinates, clamped to the edge within the dose grid's
/// cells and 0 Gy outside them (dose is zero where it was not computed). NaN doses are left out.
/// Throws std::invalid_argument for a structure volume whose values do not fit the encoding
/// (f32 values, bits beyond 16, negative labels). Pure function; safe from any thread.
/// One field per structure of `structures` (as `masks` encodes them), for drawing: kind
/// Structure, an f32 mask of 1 inside and 0 outside smoothed by a binomial [1 2 1]/4 filter along
/// each axis (its 0.5 surface follows the voxels' boundary without their staircase), on the
/// sub-grid of the structure's voxels and two voxels of margin (the structure volume's spacing,
/// direction and voxel centres, so the mask's world placement is the structure's), named as
/// computeDvh() names it, coloured from a fixed palette in structure order. Structures without a voxel are left out. Throws
/// std::invalid_argument for values that do not fit the encoding (as computeDvh()).
std::vector<Field> structureFields(const Volume& structures, const StructureMasks& masks);

std::vector<StructureDvh> computeDvh(const Volume& dose, const Volume& structures, const StructureMasks& masks,
                                     const DvhOptions& options = {});

/// The statistics of doses already gathered (any order) for voxels of voxelVolumeMm3 each.
StructureDvh dvhFromDoses(std::string name, std::vector<double> dosesGy, double voxelVolumeMm3,
                          std::span<const double> vGy = {});

/// numpy.percentile(sorted, p) with the default linear interpolation; sorted ascending, p in [0, 100].
double percentile(std::span<const double> sorted, double p);

/// The cumulative DVH at each dose: percent of the structure's voxels receiving at least it.
std::vector<double> cumulativeDvh(const StructureDvh& dvh, std::span<const double> dosesGy);

}  // namespace tilecast
