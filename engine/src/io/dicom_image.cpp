#include "io/dicom_image.hpp"

#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmSequenceOfFragments.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace tilecast::io {

namespace {

namespace t = tags;

// Orientation cosines are written with a few digits; beyond this they are not unit or orthogonal.
constexpr double kOrientationTolerance = 1e-3;

Vec3 vec(const std::vector<double>& v, std::size_t first) { return {v[first], v[first + 1], v[first + 2]}; }

void readOrientation(const DicomAttributes& a, DicomImageHeader& h) {
  std::vector<double> iop = a.requireNumbers(t::kImageOrientationPatient, 6);
  Vec3 r = vec(iop, 0), c = vec(iop, 3);
  if (std::abs(length(r) - 1) > kOrientationTolerance || std::abs(length(c) - 1) > kOrientationTolerance ||
      std::abs(dot(r, c)) > kOrientationTolerance)
    a.fail(t::kImageOrientationPatient, "the row and column directions are not orthonormal unit vectors");
  // Gram–Schmidt, so that the grid's direction matrix is a rotation to double precision.
  h.rowDirection = normalize(r);
  h.columnDirection = normalize(c - h.rowDirection * dot(c, h.rowDirection));
  h.hasOrientation = true;
}

void readPlane(const DicomAttributes& a, DicomImageHeader& h) {
  if (a.has(t::kImagePositionPatient)) {
    h.positionMm = vec(a.requireNumbers(t::kImagePositionPatient, 3), 0);
    h.hasPosition = true;
  }
  if (a.has(t::kImageOrientationPatient)) readOrientation(a, h);
  if (a.has(t::kPixelSpacing)) {
    std::vector<double> s = a.requireNumbers(t::kPixelSpacing, 2);
    if (!(s[0] > 0) || !(s[1] > 0)) a.fail(t::kPixelSpacing, "spacings must be positive");
    h.rowSpacingMm = s[0];
    h.columnSpacingMm = s[1];
    h.hasSpacing = true;
  }
}

void readPixelModule(const DicomAttributes& a, DicomImageHeader& h) {
  if (std::int64_t spp = a.integer(t::kSamplesPerPixel).value_or(1); spp != 1)
    a.fail(t::kSamplesPerPixel, std::to_string(spp) + " samples per pixel; only grey-scale images load");
  std::string photometric = a.text(t::kPhotometricInterpretation).value_or("MONOCHROME2");
  if (photometric != "MONOCHROME1" && photometric != "MONOCHROME2")
    a.fail(t::kPhotometricInterpretation, "'" + photometric + "': only MONOCHROME1/2 images load");
  h.rows = a.requireInteger(t::kRows);
  h.columns = a.requireInteger(t::kColumns);
  if (h.rows < 1) a.fail(t::kRows, "must be positive, got " + std::to_string(h.rows));
  if (h.columns < 1) a.fail(t::kColumns, "must be positive, got " + std::to_string(h.columns));
  if (std::optional<std::int64_t> n = a.integer(t::kNumberOfFrames)) {
    if (*n < 1) a.fail(t::kNumberOfFrames, "must be positive, got " + std::to_string(*n));
    h.frames = *n;
    h.framesGiven = true;
  }
  h.bitsAllocated = int(a.requireInteger(t::kBitsAllocated));
  if (h.bitsAllocated != 8 && h.bitsAllocated != 16 && h.bitsAllocated != 32)
    a.fail(t::kBitsAllocated, std::to_string(h.bitsAllocated) + "; only 8, 16 and 32 are supported");
  h.bitsStored = int(a.integer(t::kBitsStored).value_or(h.bitsAllocated));
  if (h.bitsStored < 1 || h.bitsStored > h.bitsAllocated)
    a.fail(t::kBitsStored, std::to_string(h.bitsStored) + " does not fit in BitsAllocated " +
                               std::to_string(h.bitsAllocated));
  h.highBit = int(a.integer(t::kHighBit).value_or(h.bitsStored - 1));
  if (h.highBit < h.bitsStored - 1 || h.highBit >= h.bitsAllocated)
    a.fail(t::kHighBit, std::to_string(h.highBit) + " is inconsistent with BitsStored " +
                            std::to_string(h.bitsStored));
  std::int64_t representation = a.integer(t::kPixelRepresentation).value_or(0);
  if (representation != 0 && representation != 1)
    a.fail(t::kPixelRepresentation, "must be 0 (unsigned) or 1 (signed), got " + std::to_string(representation));
  h.isSigned = representation == 1;
}

template <class T> void maskStored(std::span<std::byte> data, int bitsStored, int highBit) {
  using U = std::make_unsigned_t<T>;
  constexpr int kBits = int(sizeof(T) * 8);
  if (bitsStored == kBits) return;
  int shift = highBit + 1 - bitsStored;
  U mask = U((U(1) << bitsStored) - 1);
  for (std::size_t i = 0; i + sizeof(T) <= data.size(); i += sizeof(T)) {
    U u;
    std::memcpy(&u, data.data() + i, sizeof u);
    u = U((u >> shift) & mask);
    // Sign-extend from the stored width: the bits above it may hold overlays or garbage.
    if (std::is_signed_v<T> && (u >> (bitsStored - 1)) & 1) u = U(u | U(~mask));
    std::memcpy(data.data() + i, &u, sizeof u);
  }
}

void maskAll(const DicomImageHeader& h, std::span<std::byte> out) {
  switch (h.storedType()) {
    case ElementType::U8: maskStored<std::uint8_t>(out, h.bitsStored, h.highBit); break;
    case ElementType::I8: maskStored<std::int8_t>(out, h.bitsStored, h.highBit); break;
    case ElementType::U16: maskStored<std::uint16_t>(out, h.bitsStored, h.highBit); break;
    case ElementType::I16: maskStored<std::int16_t>(out, h.bitsStored, h.highBit); break;
    case ElementType::U32: maskStored<std::uint32_t>(out, h.bitsStored, h.highBit); break;
    default: maskStored<std::int32_t>(out, h.bitsStored, h.highBit); break;
  }
}

void copyNative(const DicomObject& object, const DicomImageHeader& h, const gdcm::DataElement& de,
                std::span<std::byte> out) {
  const gdcm::ByteValue* bv = de.GetByteValue();
  std::uint64_t have = bv ? std::uint64_t(std::uint32_t(bv->GetLength())) : 0;
  if (have < out.size())
    throw VolumeError(object.file(), tagName(tags::kPixelData),
                      "holds " + std::to_string(have) + " bytes but Rows × Columns × NumberOfFrames × " +
                          "BitsAllocated/8 = " + std::to_string(h.rows) + " × " + std::to_string(h.columns) +
                          " × " + std::to_string(h.frames) + " × " + std::to_string(h.bitsAllocated / 8) + " = " +
                          std::to_string(out.size()) + " (truncated pixel data)");
  std::memcpy(out.data(), bv->GetPointer(), out.size());
  if (!h.transferSyntax.bigEndian || h.bitsAllocated == 8) return;
  // GDCM swaps OW data of a big-endian file in 16-bit words as it reads; 32-bit samples then
  // still have their halves the wrong way round. OB data it leaves as written.
  if (de.GetVR() == gdcm::VR::OW) {
    if (h.bitsAllocated == 32)
      for (std::size_t i = 0; i + 4 <= out.size(); i += 4) {
        std::swap(out[i], out[i + 2]);
        std::swap(out[i + 1], out[i + 3]);
      }
  } else {
    swapBytes(out, std::size_t(h.bitsAllocated / 8));
  }
}

void decodeEncapsulated(const DicomObject& object, const DicomImageHeader& h, const gdcm::DataElement& de,
                        std::span<std::byte> out) {
  if (!de.GetSequenceOfFragments())
    throw VolumeError(object.file(), tagName(tags::kPixelData),
                      "the transfer syntax " + h.transferSyntax.name + " is encapsulated but the pixel data is not");
  gdcm::Image image;
  image.SetNumberOfDimensions(3);
  unsigned dims[3] = {unsigned(h.columns), unsigned(h.rows), unsigned(h.frames)};
  image.SetDimensions(dims);
  image.SetPixelFormat(gdcm::PixelFormat(1, static_cast<unsigned short>(h.bitsAllocated),
                                         static_cast<unsigned short>(h.bitsStored),
                                         static_cast<unsigned short>(h.highBit), h.isSigned ? 1 : 0));
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  image.SetTransferSyntax(gdcm::TransferSyntax::GetTSType(h.transferSyntax.uid.c_str()));
  image.SetDataElement(de);
  if (image.GetBufferLength() != out.size())
    throw VolumeError(object.file(), tagName(tags::kPixelData),
                      "GDCM expects " + std::to_string(image.GetBufferLength()) + " decoded bytes, the header " +
                          std::to_string(out.size()));
  if (!image.GetBuffer(reinterpret_cast<char*>(out.data())))
    throw VolumeError(object.file(), tagName(tags::kPixelData),
                      "cannot decode the " + h.transferSyntax.name + " pixel data of " + std::to_string(h.frames) +
                          " frame(s) of " + std::to_string(h.columns) + "×" + std::to_string(h.rows) +
                          " (corrupt, truncated, or fewer fragments than frames)");
}

}  // namespace

// Objects that never hold pixels, and any object without a single Image Pixel attribute.
bool isImageObject(const io::DicomAttributes& a) {
  static const char* kNonImage[] = {"RTSTRUCT", "RTPLAN", "RTRECORD", "SR", "KO", "PR", "REG", "DOC"};
  std::string modality = a.text(t::kModality).value_or("");
  for (const char* m : kNonImage)
    if (modality == m) return false;
  return a.has(t::kRows) || a.has(t::kColumns) || a.has(t::kBitsAllocated);
}

ElementType DicomImageHeader::storedType() const {
  switch (bitsAllocated) {
    case 8: return isSigned ? ElementType::I8 : ElementType::U8;
    case 16: return isSigned ? ElementType::I16 : ElementType::U16;
    default: return isSigned ? ElementType::I32 : ElementType::U32;
  }
}

std::uint64_t DicomImageHeader::frameBytes() const {
  std::uint64_t pixels = checkedMul(std::uint64_t(rows), std::uint64_t(columns), file, tagName(tags::kRows));
  return checkedMul(pixels, std::uint64_t(bitsAllocated / 8), file, tagName(tags::kBitsAllocated));
}

DicomImageHeader readImageHeader(const DicomObject& object) {
  const DicomAttributes& a = object.attributes();
  DicomImageHeader h;
  h.file = object.file();
  h.transferSyntax = object.transferSyntax();
  h.modality = a.text(t::kModality).value_or("");
  h.seriesUid = a.text(t::kSeriesInstanceUid).value_or("");
  h.seriesDescription = a.text(t::kSeriesDescription).value_or("");
  h.frameOfReferenceUid = a.text(t::kFrameOfReferenceUid).value_or("");
  readPixelModule(a, h);
  readPlane(a, h);
  std::optional<double> slope = a.number(t::kRescaleSlope), intercept = a.number(t::kRescaleIntercept);
  if (slope && !(std::isfinite(*slope) && *slope != 0)) a.fail(t::kRescaleSlope, "must be finite and non-zero");
  if (intercept && !std::isfinite(*intercept)) a.fail(t::kRescaleIntercept, "must be finite");
  h.hasRescale = slope || intercept;
  h.slope = slope.value_or(1);
  h.intercept = intercept.value_or(0);
  h.rescaleType = a.text(t::kRescaleType).value_or("");
  h.sliceThicknessMm = std::max(0.0, a.number(t::kSliceThickness).value_or(0));
  h.spacingBetweenSlicesMm = std::max(0.0, a.number(t::kSpacingBetweenSlices).value_or(0));
  return h;
}

void requirePlane(const DicomImageHeader& h) {
  auto missing = [&](const DicomTag& tag) {
    return VolumeError(h.file, tagName(tag), "missing (required to place the image in space)");
  };
  if (!h.hasPosition) throw missing(t::kImagePositionPatient);
  if (!h.hasOrientation) throw missing(t::kImageOrientationPatient);
  if (!h.hasSpacing) throw missing(t::kPixelSpacing);
}

void decodePixels(const DicomObject& object, const DicomImageHeader& h, std::span<std::byte> out) {
  const gdcm::Tag pixelTag(0x7FE0, 0x0010);
  if (!object.dataSet().FindDataElement(pixelTag))
    throw VolumeError(object.file(), tagName(tags::kPixelData), "missing: the object holds no image");
  const gdcm::DataElement& de = object.dataSet().GetDataElement(pixelTag);
  if (h.transferSyntax.encapsulated)
    decodeEncapsulated(object, h, de, out);
  else
    copyNative(object, h, de, out);
  maskAll(h, out);
}

}  // namespace tilecast::io
