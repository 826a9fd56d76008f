/// @file
/// Reading and writing volumes: NRRD, MetaImage, raw, image stacks (TIFF, PNG, ...), DICOM series
/// and RTDOSE, NIfTI-1/2.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tilecast/volume.hpp"

namespace tilecast {

/// A load or save failed. what() names the file and, where one is at fault, the header field,
/// e.g. "head.nhdr: field 'sizes': expected 3 positive integers, got '256 -1 113'".
class VolumeError : public std::runtime_error {
 public:
  VolumeError(const std::filesystem::path& file, const std::string& field, const std::string& message);
  const std::filesystem::path& file() const { return m_file; }
  const std::string& field() const { return m_field; }

 private:
  std::filesystem::path m_file;
  std::string m_field;
};

/// Limits and progress reporting for every loader.
struct LoadOptions {
  /// Refuse any volume whose voxels would take more bytes than this (checked before allocating).
  std::uint64_t maxBytes = std::uint64_t{16} << 30;
  /// Called from the loading thread with the fraction done, 0..1. May be empty.
  std::function<void(double)> progress;
  /// DICOM folders holding several series: the SeriesInstanceUID to load. Empty: the folder
  /// must hold exactly one series (otherwise the error lists them).
  std::string seriesUid;
};

/// What a headerless raw file holds: loadRaw cannot know it from the file.
struct RawOptions {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  VoxelType type = VoxelType::U8;
  Vec3 spacingMm{1, 1, 1};
  Vec3 originMm{0, 0, 0};
  bool bigEndian = false;
  std::uint64_t headerBytes = 0;  ///< bytes to skip at the start of the file
};

/// Picks the reader from the extension: .nrrd/.nhdr, .mhd/.mha, .tif/.tiff (multi-page),
/// .nii/.nii.gz (NIfTI), .dcm or any file that reads as DICOM (loadDicomFile), or a directory:
/// a stack of image slices sorted by file name, or else a folder of DICOM files
/// (loadDicomSeries). Throws VolumeError.
Volume loadVolume(const std::filesystem::path& path, const LoadOptions& options = {});

/// A file as loadVolume() reads it, or a built-in phantom named "phantom:NAME" or
/// "phantom:NAME:SIZE" (see phantom.hpp; default size 128).
Volume openVolume(const std::string& spec, const LoadOptions& options = {});

Volume loadNrrd(const std::filesystem::path& path, const LoadOptions& options = {});
Volume loadMetaImage(const std::filesystem::path& path, const LoadOptions& options = {});
Volume loadRaw(const std::filesystem::path& path, const RawOptions& raw, const LoadOptions& options = {});
/// A multi-page image file (one page per slice) or several single-page files, in the given order.
Volume loadImageStack(const std::vector<std::filesystem::path>& files, const LoadOptions& options = {});

/// DICOM (through GDCM). Every loader keeps FrameOfReferenceUID, Modality and SeriesInstanceUID
/// in Volume::metadata, never a patient's name or ID. World space is LPS, DICOM's patient space:
/// the direction columns are the row direction, the column direction and their cross product,
/// and Grid::hasPatientSpace is true. Failures throw VolumeError naming the file and the
/// attribute ("Rows (0028,0010)"); nothing is allocated before the sizes in the header are
/// checked against maxBytes and the pixel data's length. Each call reads its own files and
/// shares nothing, so calls on different threads are independent.

/// True when the file reads as DICOM: "DICM" at offset 128, or a data set without the preamble.
bool isDicomFile(const std::filesystem::path& file);

/// One series of images found in a folder.
struct DicomSeriesInfo {
  std::string uid;          ///< SeriesInstanceUID
  std::string modality;     ///< CT, MR, RTDOSE, ...
  std::string description;  ///< SeriesDescription, may be empty
  std::int64_t slices = 0;  ///< images (frames) in the series
  std::int64_t files = 0;
};
/// The image series among the DICOM files directly in `folder`, by UID. Objects without pixel
/// data (RTSTRUCT, RTPLAN) and files that are not DICOM are left out.
std::vector<DicomSeriesInfo> listDicomSeries(const std::filesystem::path& folder);

/// A CT/MR (or any single-frame image) series from a folder, the one of options.seriesUid.
/// Slices are sorted by ImagePositionPatient projected on the slice normal; the slice spacing
/// comes from those positions (never SliceThickness) and must be uniform within 1%; a gantry
/// tilt (positions not along the normal), mixed sizes, orientations, spacings or frames of
/// reference are refused. RescaleSlope/Intercept are applied (CT in HU): i16 when they are
/// integers and every value fits, f32 otherwise, the stored type when there is no rescale.
/// Compressed transfer syntaxes (JPEG, JPEG-LS, JPEG 2000, RLE) decode through GDCM.
/// A series that is one RTDOSE file loads as loadDicomFile() does.
Volume loadDicomSeries(const std::filesystem::path& folder, const LoadOptions& options = {});

/// One DICOM file: an RTDOSE (f32 dose in DoseUnits, usually Gy, metadata.units "Gy"; see
/// docs/ARCHITECTURE.md for GridFrameOffsetVector), or a single image slice, which becomes a
/// one-slice volume (its thickness from SpacingBetweenSlices or SliceThickness, else 1 mm; said in
/// metadata.notes). Multi-frame images other than RTDOSE and objects without pixel data
/// (RTSTRUCT: see rt_struct.hpp) are refused.
Volume loadDicomFile(const std::filesystem::path& file, const LoadOptions& options = {});

/// NIfTI-1 or NIfTI-2, .nii or .nii.gz (through nifti2_io). The sform places the grid when its
/// code is positive, else the qform, else pixdim alone (no patient space). NIfTI's RAS world is
/// turned into LPS (x and y negated). scl_slope/scl_inter are applied as for DICOM. Types map
/// as in the other loaders (int8 → i16, wider integers and doubles → f32); 4D files with more
/// than one volume, complex and RGB data are refused.
Volume loadNifti(const std::filesystem::path& file, const LoadOptions& options = {});

/// The encoding of a written NRRD payload.
enum class NrrdEncoding { Raw, Gzip };
/// How saveNrrd writes.
struct NrrdWriteOptions {
  NrrdEncoding encoding = NrrdEncoding::Raw;
  /// Write a detached header: `path` (.nhdr) plus `path` with .raw or .raw.gz for the data.
  bool detached = false;
};
void saveNrrd(const Volume& volume, const std::filesystem::path& path, const NrrdWriteOptions& options = {});

}  // namespace tilecast
