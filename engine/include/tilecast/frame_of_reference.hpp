/// @file
/// The checks that CT, dose and structures may be combined: the same frame of reference, and grids
/// that overlap.
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "tilecast/geometry.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

/// Combining objects that do not belong together.
class GeometryMismatchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An object to combine, named for messages ("CT", "dose", "structures") with its
/// FrameOfReferenceUID (empty: unknown, e.g. NRRD).
struct FrameOfReferenceItem {
  std::string label;
  std::string frameOfReferenceUid;
};

/// Throws GeometryMismatchError when two known FrameOfReferenceUIDs differ, naming both objects
/// and UIDs, unless allowDifferent (an explicit override: the caller vouches the spaces agree).
/// Returns warnings: each object whose UID is unknown, and any override that was needed.
std::vector<std::string> checkSameFrameOfReference(std::span<const FrameOfReferenceItem> items,
                                                   bool allowDifferent = false);

/// World (LPS) bounding box of the grid's voxel cells.
Bounds3 worldBounds(const Grid& grid);

/// Throws GeometryMismatchError, giving both boxes in mm, when the cell boxes of the two grids do
/// not overlap in world space (e.g. a dose grid of another patient or frame of reference).
void checkGridsOverlap(const Grid& dose, const Grid& image, const std::string& doseLabel = "dose",
                       const std::string& imageLabel = "CT");

}  // namespace tilecast
