// DICOM RT structure sets, their rasterisation into label masks, and the checks that CT, dose
// and structures may be combined (same frame of reference, overlapping grids).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "tilecast/geometry.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

// One contour of an ROI: points in LPS mm (DICOM patient space), in the order written.
struct Contour {
  enum class Kind : std::uint8_t { ClosedPlanar, OpenPlanar, OpenNonplanar, Point };
  Kind kind = Kind::ClosedPlanar;
  std::vector<Vec3> pointsMm;
};

struct Roi {
  int number = 0;     // ROINumber
  std::string name;   // ROIName
  std::array<std::uint8_t, 3> colour{255, 255, 255};  // ROIDisplayColor (white when absent)
  bool hasColour = false;
  std::string frameOfReferenceUid;  // ReferencedFrameOfReferenceUID
  std::vector<Contour> contours;
};

// The ROIs of an RTSTRUCT, in StructureSetROISequence order. A plain value: copyable, no
// shared state.
struct StructureSet {
  std::string file;
  std::string frameOfReferenceUid;  // of the first ReferencedFrameOfReferenceSequence item
  std::vector<Roi> rois;
  std::vector<std::string> notes;   // what the parser decided on the file's behalf
};

// Reads an RTSTRUCT (with or without the DICM preamble). ROIs without a contour item are kept
// with no contours; contours whose NumberOfContourPoints disagrees with ContourData, or whose
// data is not a whole number of points, throw VolumeError naming the file and the attribute.
StructureSet loadRtStruct(const std::filesystem::path& file);

// The ROIs rasterised on `grid` as a u16 bit mask: bit b of a voxel is set when the voxel is
// inside ROI roiIndices[b] (all ROIs when empty; at most 16, else std::invalid_argument listing
// them, so the caller picks). Inside rule (docs/ARCHITECTURE.md, "RT structures"): per slice of
// the grid, the contours of the ROI's nearest contour plane within half a plane spacing, combined
// by the even-odd rule and tested at each voxel centre; a voxel counts whole or not at all. POINT
// and open contours mark nothing. Contours must lie in planes of constant k (std::invalid_argument
// otherwise). The result's metadata carries the set's frame of reference and, in notes, the bit
// of each ROI. Pure function; safe from any thread.
Volume rasterizeStructures(const StructureSet& set, const Grid& grid, std::span<const std::size_t> roiIndices = {});

// Indices of the ROIs with these names (exact match); std::invalid_argument names a missing one.
std::vector<std::size_t> findRois(const StructureSet& set, std::span<const std::string> names);

// Combining objects that do not belong together.
class GeometryMismatchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An object to combine, named for messages ("CT", "dose", "structures") with its
// FrameOfReferenceUID (empty: unknown, e.g. NRRD).
struct FrameOfReferenceItem {
  std::string label;
  std::string frameOfReferenceUid;
};

// Throws GeometryMismatchError when two known FrameOfReferenceUIDs differ, naming both objects
// and UIDs, unless allowDifferent (an explicit override: the caller vouches the spaces agree).
// Returns warnings: each object whose UID is unknown, and any override that was needed.
std::vector<std::string> checkSameFrameOfReference(std::span<const FrameOfReferenceItem> items,
                                                   bool allowDifferent = false);

// World (LPS) bounding box of the grid's voxel cells.
Bounds3 worldBounds(const Grid& grid);

// Throws GeometryMismatchError, giving both boxes in mm, when the cell boxes of the two grids do
// not overlap in world space (e.g. a dose grid of another patient or frame of reference).
void checkGridsOverlap(const Grid& dose, const Grid& image, const std::string& doseLabel = "dose",
                       const std::string& imageLabel = "CT");

}  // namespace tilecast
