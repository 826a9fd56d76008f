// RTDOSE: a multi-frame dose grid placed by GridFrameOffsetVector and scaled by DoseGridScaling,
// and loadDicomFile(), which sends one DICOM file to the right reader.
#include <cmath>
#include <cstring>
#include <new>

#include "io/dicom_image.hpp"
#include "io/rescale.hpp"

namespace tilecast {

namespace {

using io::DicomImageHeader;
namespace t = io::tags;
namespace fs = std::filesystem;

// The first offset equals ImagePositionPatient's z to this, for an absolute offset vector (mm).
constexpr double kAbsoluteOffsetToleranceMm = 1e-3;

struct FramePlacement {
  std::vector<double> alongMm;  // per frame, along the normal from ImagePositionPatient
  double spacingMm = 0;         // for a single frame: the thickness to give it
  std::vector<std::string> notes;
};

std::string offsetsField() { return tagName(t::kGridFrameOffsetVector); }

// GridFrameOffsetVector is relative (type a: the first offset is 0, the others along the
// normal from ImagePositionPatient) or absolute (type b, axial grids only: z positions whose
// first is ImagePositionPatient's z). Either way the result is relative.
std::vector<double> relativeOffsets(const DicomImageHeader& h, std::vector<double> offsets,
                                    std::vector<std::string>& notes) {
  if (offsets[0] == 0) return offsets;
  bool axial = std::abs(h.normal().z - 1) < 1e-6;
  if (axial && std::abs(offsets[0] - h.positionMm.z) <= kAbsoluteOffsetToleranceMm) {
    double z0 = offsets[0];
    for (double& o : offsets) o -= z0;
    notes.push_back("GridFrameOffsetVector holds absolute z positions (its first equals ImagePositionPatient z)");
    return offsets;
  }
  throw VolumeError(h.file, offsetsField(),
                    "starts at " + io::formatDouble(offsets[0]) +
                        " mm: neither 0 (relative offsets) nor, on an axial grid, ImagePositionPatient's z " +
                        io::formatDouble(h.positionMm.z) + " mm (absolute positions)");
}

FramePlacement placeFrames(const DicomImageHeader& h, const io::DicomAttributes& a) {
  FramePlacement p;
  std::vector<double> offsets;
  if (a.has(t::kGridFrameOffsetVector))
    offsets = a.requireNumbers(t::kGridFrameOffsetVector, 0);
  else if (h.frames > 1)
    a.fail(t::kGridFrameOffsetVector, "missing; it is required to place " + std::to_string(h.frames) + " frames");
  else
    offsets = {0.0};
  if (std::int64_t(offsets.size()) != h.frames) {
    if (h.frames != 1)
      throw VolumeError(h.file, tagName(t::kNumberOfFrames),
                        "the file has " + std::to_string(h.frames) + " frames but " + offsetsField() + " lists " +
                            std::to_string(offsets.size()) + " offsets (inconsistent frame count)");
    // One frame of pixel data is all there is to read; the offsets beyond the first describe
    // frames that are not in the file.
    p.notes.push_back("the file holds 1 frame of pixel data but GridFrameOffsetVector lists " +
                      std::to_string(offsets.size()) + " offsets; read as one frame at the first offset");
    if (offsets.size() > 1) p.spacingMm = std::abs(offsets[1] - offsets[0]);
    offsets.resize(1);
  }
  p.alongMm = relativeOffsets(h, offsets, p.notes);
  if (p.alongMm.size() == 1 && p.spacingMm <= 0) {
    p.spacingMm = h.sliceThicknessMm > 0 ? h.sliceThicknessMm : 1.0;
    p.notes.push_back("a single dose frame: " + io::formatDouble(p.spacingMm) + " mm thick");
  }
  return p;
}

std::string unitsOf(const io::DicomAttributes& a, std::vector<std::string>& notes) {
  std::string units = a.text(t::kDoseUnits).value_or("");
  if (units == "GY") return "Gy";
  if (units.empty()) notes.push_back("DoseUnits is missing: the unit of the values is unknown");
  return units;
}

template <class T>
void scaleFrames(std::span<const std::byte> stored, const std::vector<std::size_t>& order, std::size_t frameVoxels,
                 double scaling, std::span<float> out) {
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::byte* src = stored.data() + order[k] * frameVoxels * sizeof(T);
    for (std::size_t i = 0; i < frameVoxels; ++i) {
      T v;
      std::memcpy(&v, src + i * sizeof(T), sizeof v);
      out[k * frameVoxels + i] = float(double(v) * scaling);
    }
  }
}

void scaleAll(const DicomImageHeader& h, std::span<const std::byte> stored, const std::vector<std::size_t>& order,
              double scaling, Volume& v) {
  std::size_t n = std::size_t(h.rows * h.columns);
  std::span<float> out = v.voxels<float>();
  switch (h.storedType()) {
    case io::ElementType::U8: scaleFrames<std::uint8_t>(stored, order, n, scaling, out); break;
    case io::ElementType::I8: scaleFrames<std::int8_t>(stored, order, n, scaling, out); break;
    case io::ElementType::U16: scaleFrames<std::uint16_t>(stored, order, n, scaling, out); break;
    case io::ElementType::I16: scaleFrames<std::int16_t>(stored, order, n, scaling, out); break;
    case io::ElementType::U32: scaleFrames<std::uint32_t>(stored, order, n, scaling, out); break;
    default: scaleFrames<std::int32_t>(stored, order, n, scaling, out); break;
  }
}

Volume loadRtDose(const io::DicomObject& object, const DicomImageHeader& h, const LoadOptions& options) {
  const io::DicomAttributes& a = object.attributes();
  io::requirePlane(h);
  FramePlacement place = placeFrames(h, a);
  io::SliceOrder order = io::orderSlices(
      place.alongMm, [](std::size_t i) { return "frame " + std::to_string(i); }, h.file, offsetsField());
  double spacing = place.alongMm.size() > 1 ? order.spacingMm : place.spacingMm;
  Vec3 origin = h.positionMm + h.normal() * place.alongMm[order.order[0]];
  Grid grid = io::planeGrid(h, origin, h.frames, spacing);

  std::uint64_t frameBytes = h.frameBytes();
  std::uint64_t storedBytes = io::checkAllocation(std::uint64_t(h.frames), std::size_t(frameBytes), options, h.file,
                                                  tagName(t::kNumberOfFrames), "the stored dose frames");
  io::checkAllocation(std::uint64_t(grid.voxelCount()), sizeof(float), options, h.file, tagName(t::kNumberOfFrames),
                      "the dose voxels (f32)");
  if (!h.transferSyntax.encapsulated && io::fileSize(h.file, h.file, "") < storedBytes)
    throw VolumeError(h.file, tagName(t::kPixelData),
                      "the file is smaller than the " + std::to_string(storedBytes) +
                          " bytes of pixel data its header describes: truncated");
  double scaling = a.number(t::kDoseGridScaling).value_or(1.0);
  if (!a.has(t::kDoseGridScaling)) place.notes.push_back("DoseGridScaling is missing: taken as 1");
  if (!std::isfinite(scaling) || !(scaling > 0)) a.fail(t::kDoseGridScaling, "must be positive and finite");

  Volume v;
  std::vector<std::byte> stored;
  try {
    stored.resize(std::size_t(storedBytes));
    v = Volume(grid, VoxelType::F32);
  } catch (const std::bad_alloc&) {
    throw VolumeError(h.file, "", "out of memory for " + std::to_string(storedBytes) + " bytes of dose");
  }
  io::decodePixels(object, h, stored);
  scaleAll(h, stored, order.order, scaling, v);
  v.updateRange();
  v.name = h.file.string();
  v.metadata.modality = "RTDOSE";
  v.metadata.seriesUid = h.seriesUid;
  v.metadata.frameOfReferenceUid = h.frameOfReferenceUid;
  v.metadata.units = unitsOf(a, place.notes);
  for (const io::DicomTag& tag : {t::kDoseType, t::kDoseSummationType})
    if (std::optional<std::string> s = a.text(tag); s && !s->empty())
      place.notes.push_back(std::string(tag.keyword) + " " + *s);
  v.metadata.notes = place.notes;
  if (options.progress) options.progress(1.0);
  return v;
}

}  // namespace

bool isDicomFile(const std::filesystem::path& file) {
  std::error_code ec;
  return fs::is_regular_file(file, ec) && io::looksLikeDicom(file);
}

Volume loadDicomFile(const std::filesystem::path& file, const LoadOptions& options) {
  io::DicomImageHeader header;
  {
    io::DicomObject object = io::DicomObject::open(file, false);
    const io::DicomAttributes& a = object.attributes();
    std::string modality = a.text(t::kModality).value_or("");
    if (!io::isImageObject(a))
      throw VolumeError(file, tagName(t::kPixelData),
                        "the object (Modality " + (modality.empty() ? std::string("unknown") : modality) +
                            ") holds no image" +
                            (modality == "RTSTRUCT" ? "; structures load with loadRtStruct() or `tilecast dvh "
                                                      "--structures`"
                                                    : ""));
    header = io::readImageHeader(object);
  }
  if (header.modality == "RTDOSE") {
    io::DicomObject object = io::DicomObject::open(file, true);
    return loadRtDose(object, header, options);
  }
  if (header.frames > 1)
    throw VolumeError(file, tagName(t::kNumberOfFrames),
                      std::to_string(header.frames) + " frames: multi-frame " + header.modality +
                          " images (enhanced IODs) are not supported; only RTDOSE may be multi-frame");
  return io::loadDicomSlice(header, options);
}

}  // namespace tilecast
