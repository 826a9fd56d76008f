/// @file
/// RT structures rasterised into label masks on a grid.
#pragma once

#include <span>

#include "tilecast/rt_struct.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

/// The ROIs rasterised on `grid` as a u16 bit mask: bit b of a voxel is set when the voxel is
/// inside ROI roiIndices[b] (all ROIs when empty; at most 16, else std::invalid_argument listing
/// them, so the caller picks). Inside rule (docs/ARCHITECTURE.md, "RT structures"): per slice of
/// the grid, the contours of the ROI's nearest contour plane within half a plane spacing, combined
/// by the even-odd rule and tested at each voxel centre; a voxel counts whole or not at all. POINT
/// and open contours mark nothing. Contours must lie in planes of constant k (std::invalid_argument
/// otherwise). The result's metadata carries the set's frame of reference and, in notes, the bit
/// of each ROI. Pure function; safe from any thread.
Volume rasterizeStructures(const StructureSet& set, const Grid& grid, std::span<const std::size_t> roiIndices = {});

}  // namespace tilecast
