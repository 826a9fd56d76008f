// The image part of a DICOM object (Image Pixel and Image Plane modules): its header, checked
// before anything is allocated, and its pixel data decoded through GDCM's codecs.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/dicom_object.hpp"
#include "io/io_util.hpp"
#include "io/rescale.hpp"

namespace tilecast::io {

struct DicomImageHeader {
  fs::path file;
  std::string modality, seriesUid, seriesDescription, frameOfReferenceUid;
  std::int64_t rows = 0, columns = 0;
  std::int64_t frames = 1;
  bool framesGiven = false;  // NumberOfFrames present
  int bitsAllocated = 0, bitsStored = 0, highBit = 0;
  bool isSigned = false;
  // Image plane; `has*` false when the attribute is absent (a lone slice may do without).
  bool hasPosition = false, hasOrientation = false, hasSpacing = false;
  Vec3 positionMm;                  // ImagePositionPatient: centre of the first pixel, LPS
  Vec3 rowDirection{1, 0, 0};       // along a row: direction of increasing column index
  Vec3 columnDirection{0, 1, 0};    // down a column: direction of increasing row index
  double rowSpacingMm = 1, columnSpacingMm = 1;  // PixelSpacing: between rows, between columns
  double sliceThicknessMm = 0, spacingBetweenSlicesMm = 0;  // 0: absent
  bool hasRescale = false;
  double slope = 1, intercept = 0;
  std::string rescaleType;
  TransferSyntaxInfo transferSyntax;

  ElementType storedType() const;
  std::uint64_t frameBytes() const;  // rows × columns × BitsAllocated/8, overflow-checked
  Vec3 normal() const { return normalize(cross(rowDirection, columnDirection)); }
};

// Whether the object can hold pixels: not of a modality that never does (RTSTRUCT, RTPLAN,
// SR, ...) and with at least one Image Pixel attribute (Rows, Columns, BitsAllocated).
bool isImageObject(const DicomAttributes& attributes);

// Reads and checks the header: one sample per pixel, MONOCHROME, BitsAllocated 8, 16 or 32,
// BitsStored ≤ BitsAllocated, positive Rows/Columns/NumberOfFrames, orthonormal orientation.
// Plane attributes are optional here; loaders that need them call requirePlane().
DicomImageHeader readImageHeader(const DicomObject& object);
void requirePlane(const DicomImageHeader& header);

// A lone image slice as a one-slice volume (dicom_series.cpp).
Volume loadDicomSlice(const DicomImageHeader& header, const LoadOptions& options);

// Decodes frames × rows × columns stored values into out (its size must be frames × frameBytes),
// in native byte order, masked to BitsStored and sign-extended. Native transfer syntaxes are
// checked against the pixel data's length first; encapsulated ones (JPEG, JPEG-LS, JPEG 2000,
// RLE) go through GDCM's codecs. Throws VolumeError naming PixelData.
void decodePixels(const DicomObject& object, const DicomImageHeader& header, std::span<std::byte> out);

// Slices (or dose frames) at positions along the normal, in any order: the order that sorts them
// ascending and their spacing. Throws VolumeError(blame, field) when two coincide or a gap is
// more than kSliceGapTolerance off the mean gap; `label(i)` names slice i in messages.
inline constexpr double kSliceGapTolerance = 0.01;
struct SliceOrder {
  std::vector<std::size_t> order;
  double spacingMm = 0;  // 0 for a single slice
};
SliceOrder orderSlices(const std::vector<double>& alongMm, const std::function<std::string(std::size_t)>& label,
                       const fs::path& blame, const std::string& field);

// The grid of slices of this header's plane: origin at the first slice's first pixel, axes along
// the row direction, the column direction and the normal, LPS.
Grid planeGrid(const DicomImageHeader& header, Vec3 originMm, std::int64_t slices, double sliceSpacingMm);

}  // namespace tilecast::io
