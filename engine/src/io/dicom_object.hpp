// One DICOM file read through GDCM, with typed, checked access to its attributes. Every failure
// is a VolumeError naming the file and the attribute by keyword and tag, e.g.
// "ct/1.dcm: field 'ImagePositionPatient (0020,0032)': expected 3 numbers, got '1\2'".
// Internal to the engine: the only place outside io/dicom_*.cpp that sees a GDCM type.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tilecast/volume_io.hpp"

namespace gdcm {
class DataSet;
class DataElement;
class File;
class Reader;
}  // namespace gdcm

namespace tilecast::io {

namespace fs = std::filesystem;

struct DicomTag {
  std::uint16_t group, element;
  const char* keyword;
};

// "Rows (0028,0010)": how errors name an attribute.
std::string tagName(const DicomTag& tag);

namespace tags {
inline constexpr DicomTag kSopClassUid{0x0008, 0x0016, "SOPClassUID"};
inline constexpr DicomTag kModality{0x0008, 0x0060, "Modality"};
inline constexpr DicomTag kSeriesDescription{0x0008, 0x103E, "SeriesDescription"};
inline constexpr DicomTag kSliceThickness{0x0018, 0x0050, "SliceThickness"};
inline constexpr DicomTag kSpacingBetweenSlices{0x0018, 0x0088, "SpacingBetweenSlices"};
inline constexpr DicomTag kSeriesInstanceUid{0x0020, 0x000E, "SeriesInstanceUID"};
inline constexpr DicomTag kImagePositionPatient{0x0020, 0x0032, "ImagePositionPatient"};
inline constexpr DicomTag kImageOrientationPatient{0x0020, 0x0037, "ImageOrientationPatient"};
inline constexpr DicomTag kFrameOfReferenceUid{0x0020, 0x0052, "FrameOfReferenceUID"};
inline constexpr DicomTag kSamplesPerPixel{0x0028, 0x0002, "SamplesPerPixel"};
inline constexpr DicomTag kPhotometricInterpretation{0x0028, 0x0004, "PhotometricInterpretation"};
inline constexpr DicomTag kNumberOfFrames{0x0028, 0x0008, "NumberOfFrames"};
inline constexpr DicomTag kRows{0x0028, 0x0010, "Rows"};
inline constexpr DicomTag kColumns{0x0028, 0x0011, "Columns"};
inline constexpr DicomTag kPixelSpacing{0x0028, 0x0030, "PixelSpacing"};
inline constexpr DicomTag kBitsAllocated{0x0028, 0x0100, "BitsAllocated"};
inline constexpr DicomTag kBitsStored{0x0028, 0x0101, "BitsStored"};
inline constexpr DicomTag kHighBit{0x0028, 0x0102, "HighBit"};
inline constexpr DicomTag kPixelRepresentation{0x0028, 0x0103, "PixelRepresentation"};
inline constexpr DicomTag kRescaleIntercept{0x0028, 0x1052, "RescaleIntercept"};
inline constexpr DicomTag kRescaleSlope{0x0028, 0x1053, "RescaleSlope"};
inline constexpr DicomTag kRescaleType{0x0028, 0x1054, "RescaleType"};
inline constexpr DicomTag kDoseUnits{0x3004, 0x0002, "DoseUnits"};
inline constexpr DicomTag kDoseType{0x3004, 0x0004, "DoseType"};
inline constexpr DicomTag kDoseSummationType{0x3004, 0x000A, "DoseSummationType"};
inline constexpr DicomTag kGridFrameOffsetVector{0x3004, 0x000C, "GridFrameOffsetVector"};
inline constexpr DicomTag kDoseGridScaling{0x3004, 0x000E, "DoseGridScaling"};
inline constexpr DicomTag kReferencedFrameOfReferenceSequence{0x3006, 0x0010,
                                                               "ReferencedFrameOfReferenceSequence"};
inline constexpr DicomTag kStructureSetRoiSequence{0x3006, 0x0020, "StructureSetROISequence"};
inline constexpr DicomTag kRoiNumber{0x3006, 0x0022, "ROINumber"};
inline constexpr DicomTag kReferencedFrameOfReferenceUid{0x3006, 0x0024, "ReferencedFrameOfReferenceUID"};
inline constexpr DicomTag kRoiName{0x3006, 0x0026, "ROIName"};
inline constexpr DicomTag kRoiDisplayColor{0x3006, 0x002A, "ROIDisplayColor"};
inline constexpr DicomTag kRoiContourSequence{0x3006, 0x0039, "ROIContourSequence"};
inline constexpr DicomTag kContourSequence{0x3006, 0x0040, "ContourSequence"};
inline constexpr DicomTag kContourGeometricType{0x3006, 0x0042, "ContourGeometricType"};
inline constexpr DicomTag kNumberOfContourPoints{0x3006, 0x0046, "NumberOfContourPoints"};
inline constexpr DicomTag kContourData{0x3006, 0x0050, "ContourData"};
inline constexpr DicomTag kReferencedRoiNumber{0x3006, 0x0084, "ReferencedROINumber"};
inline constexpr DicomTag kPixelData{0x7FE0, 0x0010, "PixelData"};
}  // namespace tags

// True when the file starts like DICOM: "DICM" at offset 128, or (for files written without the
// preamble, like the RTSTRUCT in the shared data) a group 0002 or 0008 element that GDCM parses.
bool looksLikeDicom(const fs::path& file);

struct TransferSyntaxInfo {
  std::string uid;
  std::string name;  // for messages, e.g. "RLE Lossless"
  bool encapsulated = false;
  bool bigEndian = false;
};

// Attribute access over one data set: the file's top level or an item of a sequence. Text
// values come back without DICOM's padding (trailing spaces and NULs). Multi-valued numbers
// are split at '\'. `where` prefixes each field name, e.g. "ROIContourSequence[2] > ".
class DicomAttributes {
 public:
  DicomAttributes(const gdcm::DataSet& dataSet, fs::path file, std::string where = {});

  bool has(const DicomTag& tag) const;
  // nullopt when absent; an empty string when present without a value.
  std::optional<std::string> text(const DicomTag& tag) const;
  std::string requireText(const DicomTag& tag) const;
  std::optional<double> number(const DicomTag& tag) const;  // absent or empty: nullopt
  double requireNumber(const DicomTag& tag) const;
  // count 0: any number of values (at least one).
  std::vector<double> requireNumbers(const DicomTag& tag, std::size_t count) const;
  std::int64_t requireInteger(const DicomTag& tag) const;  // IS or US
  std::optional<std::int64_t> integer(const DicomTag& tag) const;
  // The items of a sequence (also one written with VR UN), each with its own prefix.
  std::vector<DicomAttributes> items(const DicomTag& sequence) const;

  const fs::path& file() const { return m_file; }
  std::string field(const DicomTag& tag) const { return m_where + tagName(tag); }
  [[noreturn]] void fail(const DicomTag& tag, const std::string& message) const;

 private:
  const gdcm::DataElement* find(const DicomTag& tag) const;

  const gdcm::DataSet* m_dataSet;
  const gdcm::File* m_gdcmFile = nullptr;  // set for the file's top level only
  fs::path m_file;
  std::string m_where;
  std::shared_ptr<const void> m_keepAlive;  // sequence items outlive the call that found them
  friend class DicomObject;
};

// An open DICOM file. Not copyable; the attributes it hands out refer into it.
class DicomObject {
 public:
  // Reads the header only (up to the pixel data) or the whole file.
  static DicomObject open(const fs::path& file, bool withPixels);
  DicomObject(DicomObject&&) noexcept;
  DicomObject& operator=(DicomObject&&) noexcept;
  ~DicomObject();

  const DicomAttributes& attributes() const { return *m_attributes; }
  const gdcm::DataSet& dataSet() const;
  TransferSyntaxInfo transferSyntax() const;
  const fs::path& file() const { return m_file; }

 private:
  DicomObject() = default;
  std::unique_ptr<gdcm::Reader> m_reader;
  std::unique_ptr<DicomAttributes> m_attributes;
  fs::path m_file;
};

}  // namespace tilecast::io
