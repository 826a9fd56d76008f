/// @file
/// DICOM RT structure sets: the ROIs and their contours, as read from an RTSTRUCT.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tilecast/geometry.hpp"

namespace tilecast {

/// One contour of an ROI: points in LPS mm (DICOM patient space), in the order written.
struct Contour {
  enum class Kind : std::uint8_t { ClosedPlanar, OpenPlanar, OpenNonplanar, Point };
  Kind kind = Kind::ClosedPlanar;
  std::vector<Vec3> pointsMm;
};

struct Roi {
  int number = 0;     ///< ROINumber
  std::string name;   ///< ROIName
  std::array<std::uint8_t, 3> colour{255, 255, 255};  ///< ROIDisplayColor (white when absent)
  bool hasColour = false;
  std::string frameOfReferenceUid;  ///< ReferencedFrameOfReferenceUID
  std::vector<Contour> contours;
};

/// The ROIs of an RTSTRUCT, in StructureSetROISequence order. A plain value: copyable, no
/// shared state.
struct StructureSet {
  std::string file;
  std::string frameOfReferenceUid;  ///< of the first ReferencedFrameOfReferenceSequence item
  std::vector<Roi> rois;
  std::vector<std::string> notes;   ///< what the parser decided on the file's behalf
};

/// Reads an RTSTRUCT (with or without the DICM preamble). ROIs without a contour item are kept
/// with no contours; contours whose NumberOfContourPoints disagrees with ContourData, or whose
/// data is not a whole number of points, throw VolumeError naming the file and the attribute.
StructureSet loadRtStruct(const std::filesystem::path& file);

/// Indices of the ROIs with these names (exact match); std::invalid_argument names a missing one.
std::vector<std::size_t> findRois(const StructureSet& set, std::span<const std::string> names);

/// The ROIs as "0 Brainstem, 1 SpinalCord, ...": index and name, for messages.
std::string describeRois(const StructureSet& set);

}  // namespace tilecast
