// DICOM image series from a folder: scanning headers, grouping by series, ordering the slices in
// space, and reading their pixels into one volume.
#include <algorithm>
#include <cmath>
#include <map>
#include <new>
#include <numeric>

#include "io/dicom_image.hpp"
#include "io/rescale.hpp"

namespace tilecast {

namespace {

using io::DicomImageHeader;
namespace t = io::tags;
namespace fs = std::filesystem;

// Per-slice geometry read with a few printed digits agrees to this (relative, or cosines).
constexpr double kSameGeometryTolerance = 1e-4;
// A slice may sit this far off the line through the first one along the normal (mm, plus a
// fraction of the distance along it, ≈ 0.06°) before the series counts as tilted.
constexpr double kTiltOffsetMm = 0.05;
constexpr double kTiltSlope = 1e-3;

std::vector<fs::path> dicomFilesIn(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    std::error_code typeError;
    if (entry.is_regular_file(typeError) && io::looksLikeDicom(entry.path())) files.push_back(entry.path());
  }
  if (ec) throw VolumeError(folder, "", "cannot list the directory: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

// Image headers by SeriesInstanceUID; objects without pixels (RTSTRUCT, RTPLAN) are left out.
std::map<std::string, std::vector<DicomImageHeader>> scanSeries(const fs::path& folder) {
  std::map<std::string, std::vector<DicomImageHeader>> series;
  for (const fs::path& file : dicomFilesIn(folder)) {
    io::DicomObject object = io::DicomObject::open(file, false);
    if (!io::isImageObject(object.attributes())) continue;
    DicomImageHeader h = io::readImageHeader(object);
    if (h.seriesUid.empty()) object.attributes().fail(t::kSeriesInstanceUid, "missing; cannot group the slices");
    series[h.seriesUid].push_back(std::move(h));
  }
  if (series.empty()) throw VolumeError(folder, "", "the folder holds no DICOM images");
  return series;
}

DicomSeriesInfo infoOf(const std::vector<DicomImageHeader>& headers) {
  DicomSeriesInfo info{headers[0].seriesUid, headers[0].modality, headers[0].seriesDescription, 0,
                       std::int64_t(headers.size())};
  for (const DicomImageHeader& h : headers) info.slices += h.frames;
  return info;
}

std::string listing(const std::vector<DicomSeriesInfo>& all) {
  std::string out;
  for (const DicomSeriesInfo& s : all)
    out += "\n  " + s.uid + "  " + s.modality + "  '" + s.description + "'  " + std::to_string(s.slices) +
           " slices";
  return out;
}

const std::vector<DicomImageHeader>& chooseSeries(const std::map<std::string, std::vector<DicomImageHeader>>& series,
                                                  const fs::path& folder, const std::string& uid) {
  std::vector<DicomSeriesInfo> all;
  for (const auto& [key, headers] : series) all.push_back(infoOf(headers));
  if (!uid.empty()) {
    auto it = series.find(uid);
    if (it == series.end())
      throw VolumeError(folder, tagName(t::kSeriesInstanceUid),
                        "no series '" + uid + "' in the folder; it holds:" + listing(all));
    return it->second;
  }
  if (series.size() > 1)
    throw VolumeError(folder, tagName(t::kSeriesInstanceUid),
                      "the folder holds " + std::to_string(series.size()) +
                          " series; choose one by its UID (LoadOptions::seriesUid, --series):" + listing(all));
  return series.begin()->second;
}

bool near(double a, double b) { return std::abs(a - b) <= kSameGeometryTolerance * std::max(1.0, std::abs(b)); }

[[noreturn]] void mixed(const DicomImageHeader& h, const DicomImageHeader& first, const io::DicomTag& tag,
                        const std::string& what) {
  throw VolumeError(h.file, tagName(tag),
                    what + " differs from " + first.file.filename().string() +
                        " in the same series; mixed series are not supported");
}

void checkConsistent(const std::vector<DicomImageHeader>& headers) {
  const DicomImageHeader& f = headers[0];
  for (const DicomImageHeader& h : headers) {
    if (h.frames != 1 && headers.size() > 1)
      throw VolumeError(h.file, tagName(t::kNumberOfFrames),
                        std::to_string(h.frames) + " frames in one file of a series of " +
                            std::to_string(headers.size()) + "; multi-frame series are not supported");
    if (h.rows != f.rows) mixed(h, f, t::kRows, std::to_string(h.rows) + " rows");
    if (h.columns != f.columns) mixed(h, f, t::kColumns, std::to_string(h.columns) + " columns");
    if (h.bitsAllocated != f.bitsAllocated || h.isSigned != f.isSigned)
      mixed(h, f, t::kBitsAllocated, "the pixel type");
    if (h.hasSpacing != f.hasSpacing || !near(h.rowSpacingMm, f.rowSpacingMm) ||
        !near(h.columnSpacingMm, f.columnSpacingMm))
      mixed(h, f, t::kPixelSpacing, "the pixel spacing");
    if (std::abs(dot(h.rowDirection, f.rowDirection) - 1) > kSameGeometryTolerance ||
        std::abs(dot(h.columnDirection, f.columnDirection) - 1) > kSameGeometryTolerance)
      mixed(h, f, t::kImageOrientationPatient, "the orientation");
    if (h.frameOfReferenceUid != f.frameOfReferenceUid)
      mixed(h, f, t::kFrameOfReferenceUid, "the frame of reference");
  }
}

void checkTilt(const std::vector<DicomImageHeader>& sorted, Vec3 normal) {
  for (const DicomImageHeader& h : sorted) {
    Vec3 d = h.positionMm - sorted[0].positionMm;
    double along = dot(d, normal), offset = length(d - normal * along);
    if (offset > kTiltOffsetMm + kTiltSlope * std::abs(along))
      throw VolumeError(h.file, tagName(t::kImagePositionPatient),
                        "the slice lies " + io::formatDouble(offset) + " mm off the slice normal through " +
                            sorted[0].file.filename().string() + " (" + io::formatDouble(along) +
                            " mm along it): a gantry tilt or sheared series, which is not supported");
  }
}

// Thickness of a lone slice, which has no neighbour to measure it from.
double loneSliceSpacing(const DicomImageHeader& h, std::vector<std::string>& notes) {
  double s = h.spacingBetweenSlicesMm > 0 ? h.spacingBetweenSlicesMm : h.sliceThicknessMm;
  notes.push_back(s > 0 ? "a single slice: its thickness " + io::formatDouble(s) + " mm is taken from " +
                              (h.spacingBetweenSlicesMm > 0 ? "SpacingBetweenSlices" : "SliceThickness")
                        : "a single slice without SliceThickness: 1 mm thick");
  return s > 0 ? s : 1.0;
}

struct SortedSeries {
  std::vector<DicomImageHeader> slices;
  Grid grid;
  std::vector<std::string> notes;
};

SortedSeries sortSeries(const std::vector<DicomImageHeader>& headers, const fs::path& folder) {
  checkConsistent(headers);
  for (const DicomImageHeader& h : headers) io::requirePlane(h);
  Vec3 normal = headers[0].normal();
  std::vector<double> along;
  for (const DicomImageHeader& h : headers) along.push_back(dot(h.positionMm, normal));
  io::SliceOrder order = io::orderSlices(
      along, [&](std::size_t i) { return headers[i].file.filename().string(); }, folder,
      tagName(t::kImagePositionPatient));
  SortedSeries out;
  for (std::size_t i : order.order) out.slices.push_back(headers[i]);
  checkTilt(out.slices, normal);
  double spacing = out.slices.size() > 1 ? order.spacingMm : loneSliceSpacing(out.slices[0], out.notes);
  double thickness = out.slices[0].sliceThicknessMm;
  if (out.slices.size() > 1 && thickness > 0 && std::abs(thickness - spacing) > 0.01 * spacing)
    out.notes.push_back("SliceThickness " + io::formatDouble(thickness) + " mm differs from the spacing of the " +
                        "slice positions, " + io::formatDouble(spacing) + " mm; the positions are used");
  out.grid = io::planeGrid(out.slices[0], out.slices[0].positionMm, std::int64_t(out.slices.size()), spacing);
  return out;
}

Volume readSeries(const SortedSeries& s, const fs::path& folder, const LoadOptions& options) {
  const DicomImageHeader& f = s.slices[0];
  std::uint64_t frameBytes = f.frameBytes();
  std::uint64_t total = io::checkAllocation(std::uint64_t(s.slices.size()), std::size_t(frameBytes), options, folder,
                                            tagName(t::kRows), "the stored pixels");
  for (const DicomImageHeader& h : s.slices)
    if (!h.transferSyntax.encapsulated && io::fileSize(h.file, h.file, "") < frameBytes)
      throw VolumeError(h.file, tagName(t::kPixelData),
                        "the file is smaller than one frame of pixel data (" + std::to_string(frameBytes) +
                            " bytes): truncated");
  std::vector<std::byte> stored;
  std::vector<io::Rescale> rescale;
  try {
    stored.resize(std::size_t(total));
  } catch (const std::bad_alloc&) {
    throw VolumeError(folder, "", "out of memory for " + std::to_string(total) + " bytes of pixels");
  }
  for (std::size_t k = 0; k < s.slices.size(); ++k) {
    const DicomImageHeader& h = s.slices[k];
    io::DicomObject object = io::DicomObject::open(h.file, true);
    io::decodePixels(object, h, std::span(stored).subspan(k * frameBytes, std::size_t(frameBytes)));
    rescale.push_back({h.slope, h.intercept});
    if (options.progress) options.progress(0.95 * double(k + 1) / double(s.slices.size()));
  }
  Volume v = io::rescaledVolume(stored, f.storedType(), s.grid, rescale, options, folder);
  v.metadata.modality = f.modality;
  v.metadata.seriesUid = f.seriesUid;
  v.metadata.frameOfReferenceUid = f.frameOfReferenceUid;
  v.metadata.units = f.modality == "CT" ? "HU" : f.rescaleType;
  v.metadata.notes = s.notes;
  v.name = folder.string();
  if (options.progress) options.progress(1.0);
  return v;
}

}  // namespace

namespace io {

SliceOrder orderSlices(const std::vector<double>& alongMm, const std::function<std::string(std::size_t)>& label,
                       const fs::path& blame, const std::string& field) {
  SliceOrder out;
  // A NaN would make the order below no strict weak ordering, which the sort may not be given.
  for (std::size_t i = 0; i < alongMm.size(); ++i)
    if (!std::isfinite(alongMm[i]))
      throw VolumeError(blame, field, label(i) + " has no finite position along the normal (" +
                                          formatDouble(alongMm[i]) + ")");
  out.order.resize(alongMm.size());
  std::iota(out.order.begin(), out.order.end(), std::size_t{0});
  // By position, equal positions in their given order (reported below as a clash).
  std::sort(out.order.begin(), out.order.end(),
            [&](auto a, auto b) { return alongMm[a] < alongMm[b] || (alongMm[a] == alongMm[b] && a < b); });
  if (alongMm.size() < 2) return out;
  double first = alongMm[out.order.front()], last = alongMm[out.order.back()];
  out.spacingMm = (last - first) / double(alongMm.size() - 1);
  for (std::size_t i = 1; i < out.order.size(); ++i) {
    std::size_t a = out.order[i - 1], b = out.order[i];
    if (alongMm[b] - alongMm[a] <= kSliceGapTolerance * std::abs(out.spacingMm))
      throw VolumeError(blame, field,
                        label(a) + " and " + label(b) + " lie at the same position along the normal (" +
                            formatDouble(alongMm[a]) + " mm): two acquisitions in one series?");
  }
  for (std::size_t i = 1; i < out.order.size(); ++i) {
    std::size_t a = out.order[i - 1], b = out.order[i];
    double gap = alongMm[b] - alongMm[a];
    if (std::abs(gap - out.spacingMm) > kSliceGapTolerance * out.spacingMm)
      throw VolumeError(blame, field,
                        "non-uniform slice spacing: " + formatDouble(gap) + " mm between " + label(a) + " and " +
                            label(b) + ", the mean is " + formatDouble(out.spacingMm) + " mm (tolerance " +
                            formatDouble(100 * kSliceGapTolerance) + "%); missing slices?");
  }
  return out;
}

Grid planeGrid(const DicomImageHeader& h, Vec3 originMm, std::int64_t slices, double sliceSpacingMm) {
  Grid grid;
  grid.dims = {h.columns, h.rows, slices};
  // PixelSpacing is (between rows, between columns): x steps along a row by the column spacing.
  grid.spacingMm = {h.columnSpacingMm, h.rowSpacingMm, sliceSpacingMm};
  grid.originMm = originMm;
  grid.direction = Mat3::fromColumns(h.rowDirection, h.columnDirection, h.normal());
  grid.hasPatientSpace = true;
  return grid;
}

}  // namespace io

std::vector<DicomSeriesInfo> listDicomSeries(const std::filesystem::path& folder) {
  std::vector<DicomSeriesInfo> out;
  for (const auto& [uid, headers] : scanSeries(folder)) out.push_back(infoOf(headers));
  return out;
}

Volume loadDicomSeries(const std::filesystem::path& folder, const LoadOptions& options) {
  auto series = scanSeries(folder);
  const std::vector<DicomImageHeader>& headers = chooseSeries(series, folder, options.seriesUid);
  if (headers.size() == 1) return loadDicomFile(headers[0].file, options);
  if (headers[0].modality == "RTDOSE") {
    std::string message = "the RTDOSE series " + headers[0].seriesUid + " is " + std::to_string(headers.size()) +
                          " files, each a whole dose grid; load one of them as a file:";
    for (const DicomImageHeader& h : headers) message.append(" ").append(h.file.filename().string());
    throw VolumeError(folder, tagName(t::kSeriesInstanceUid), message);
  }
  return readSeries(sortSeries(headers, folder), folder, options);
}

namespace io {

// A lone image slice as a one-slice series; used by loadDicomFile.
Volume loadDicomSlice(const DicomImageHeader& header, const LoadOptions& options) {
  std::vector<DicomImageHeader> one{header};
  SortedSeries s = sortSeries(one, header.file);
  Volume v = readSeries(s, header.file, options);
  v.name = header.file.string();
  return v;
}

}  // namespace io

}  // namespace tilecast
