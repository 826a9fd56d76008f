// RTSTRUCT: ROI names and numbers from StructureSetROISequence, their contours and colours from
// ROIContourSequence.
#include <cmath>
#include <map>

#include "io/dicom_object.hpp"
#include "io/io_util.hpp"
#include "tilecast/rt_struct.hpp"

namespace tilecast {

namespace {

namespace t = io::tags;

constexpr io::DicomTag kFrameOfReferenceUid = t::kFrameOfReferenceUid;

Contour::Kind kindOf(const io::DicomAttributes& item) {
  std::string type = item.requireText(t::kContourGeometricType);
  if (type == "CLOSED_PLANAR") return Contour::Kind::ClosedPlanar;
  if (type == "OPEN_PLANAR") return Contour::Kind::OpenPlanar;
  if (type == "OPEN_NONPLANAR") return Contour::Kind::OpenNonplanar;
  if (type == "POINT") return Contour::Kind::Point;
  item.fail(t::kContourGeometricType, "unknown type '" + type + "'");
}

Contour readContour(const io::DicomAttributes& item) {
  Contour c;
  c.kind = kindOf(item);
  std::vector<double> data = item.requireNumbers(t::kContourData, 0);
  if (data.size() % 3 != 0)
    item.fail(t::kContourData, std::to_string(data.size()) + " numbers are not a whole number of (x, y, z) points");
  std::size_t points = data.size() / 3;
  if (std::optional<std::int64_t> n = item.integer(t::kNumberOfContourPoints); n && std::uint64_t(*n) != points)
    item.fail(t::kNumberOfContourPoints,
              std::to_string(*n) + " points announced but ContourData holds " + std::to_string(points));
  for (std::size_t p = 0; p < points; ++p) c.pointsMm.push_back({data[3 * p], data[3 * p + 1], data[3 * p + 2]});
  return c;
}

std::array<std::uint8_t, 3> readColour(const io::DicomAttributes& item) {
  std::vector<double> rgb = item.requireNumbers(t::kRoiDisplayColor, 3);
  std::array<std::uint8_t, 3> out{};
  for (int i = 0; i < 3; ++i) {
    if (rgb[i] < 0 || rgb[i] > 255 || rgb[i] != std::floor(rgb[i]))
      item.fail(t::kRoiDisplayColor, "components must be integers 0..255");
    out[i] = std::uint8_t(rgb[i]);
  }
  return out;
}

// ROIs by ROINumber, in StructureSetROISequence order.
std::vector<Roi> readRois(const io::DicomAttributes& a, std::map<std::int64_t, std::size_t>& byNumber) {
  std::vector<Roi> rois;
  for (const io::DicomAttributes& item : a.items(t::kStructureSetRoiSequence)) {
    Roi roi;
    std::int64_t number = item.requireInteger(t::kRoiNumber);
    if (!byNumber.emplace(number, rois.size()).second)
      item.fail(t::kRoiNumber, "ROI number " + std::to_string(number) + " is used twice");
    roi.number = int(number);
    roi.name = item.text(t::kRoiName).value_or("");
    if (roi.name.empty()) roi.name = "ROI " + std::to_string(number);
    roi.frameOfReferenceUid = item.text(t::kReferencedFrameOfReferenceUid).value_or("");
    rois.push_back(std::move(roi));
  }
  return rois;
}

void readContours(const io::DicomAttributes& a, const std::map<std::int64_t, std::size_t>& byNumber,
                  std::vector<Roi>& rois) {
  for (const io::DicomAttributes& item : a.items(t::kRoiContourSequence)) {
    std::int64_t number = item.requireInteger(t::kReferencedRoiNumber);
    auto it = byNumber.find(number);
    if (it == byNumber.end())
      item.fail(t::kReferencedRoiNumber,
                "ROI " + std::to_string(number) + " is not in StructureSetROISequence");
    Roi& roi = rois[it->second];
    if (item.has(t::kRoiDisplayColor)) {
      roi.colour = readColour(item);
      roi.hasColour = true;
    }
    for (const io::DicomAttributes& contour : item.items(t::kContourSequence))
      roi.contours.push_back(readContour(contour));
  }
}

}  // namespace

StructureSet loadRtStruct(const std::filesystem::path& file) {
  io::DicomObject object = io::DicomObject::open(file, true);
  const io::DicomAttributes& a = object.attributes();
  std::string modality = a.text(t::kModality).value_or("");
  if (modality != "RTSTRUCT")
    a.fail(t::kModality, "'" + modality + "': not an RT structure set (RTSTRUCT)");
  StructureSet set;
  set.file = file.string();
  std::vector<io::DicomAttributes> frames = a.items(t::kReferencedFrameOfReferenceSequence);
  if (!frames.empty()) set.frameOfReferenceUid = frames[0].text(kFrameOfReferenceUid).value_or("");
  if (frames.size() > 1)
    set.notes.push_back("the structure set references " + std::to_string(frames.size()) +
                        " frames of reference; the first is the set's, each ROI keeps its own");
  std::map<std::int64_t, std::size_t> byNumber;
  set.rois = readRois(a, byNumber);
  if (set.rois.empty()) a.fail(t::kStructureSetRoiSequence, "missing or empty: the file defines no ROI");
  readContours(a, byNumber, set.rois);
  for (Roi& roi : set.rois) {
    if (roi.frameOfReferenceUid.empty()) roi.frameOfReferenceUid = set.frameOfReferenceUid;
    if (set.frameOfReferenceUid.empty()) set.frameOfReferenceUid = roi.frameOfReferenceUid;
    if (roi.contours.empty()) set.notes.push_back("ROI '" + roi.name + "' has no contours");
  }
  return set;
}

std::vector<std::size_t> findRois(const StructureSet& set, std::span<const std::string> names) {
  std::vector<std::size_t> out;
  for (const std::string& name : names) {
    auto it = std::find_if(set.rois.begin(), set.rois.end(), [&](const Roi& r) { return r.name == name; });
    if (it == set.rois.end())
      throw std::invalid_argument("no ROI '" + name + "' in " + set.file + "; it holds: " + describeRois(set));
    out.push_back(std::size_t(it - set.rois.begin()));
  }
  return out;
}

std::string describeRois(const StructureSet& set) {
  std::string out;
  for (std::size_t i = 0; i < set.rois.size(); ++i) out += (i ? ", " : "") + std::to_string(i) + " " + set.rois[i].name;
  return out;
}

}  // namespace tilecast
