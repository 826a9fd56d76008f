// Whether CT, dose and structures may be combined: one frame of reference, overlapping grids.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "tilecast/frame_of_reference.hpp"

namespace tilecast {

namespace {

std::string describe(const Bounds3& b) {
  std::ostringstream out;
  out.precision(6);
  out << "x " << b.lo.x << ".." << b.hi.x << ", y " << b.lo.y << ".." << b.hi.y << ", z " << b.lo.z << ".." << b.hi.z
      << " mm";
  return out.str();
}

}  // namespace

std::vector<std::string> checkSameFrameOfReference(std::span<const FrameOfReferenceItem> items, bool allowDifferent) {
  std::vector<std::string> warnings;
  const FrameOfReferenceItem* reference = nullptr;
  for (const FrameOfReferenceItem& item : items) {
    if (item.frameOfReferenceUid.empty()) {
      warnings.push_back(item.label + " has no FrameOfReferenceUID; it is assumed to share the others' space");
      continue;
    }
    if (!reference) {
      reference = &item;
      continue;
    }
    if (item.frameOfReferenceUid == reference->frameOfReferenceUid) continue;
    std::string message = reference->label + " (FrameOfReferenceUID " + reference->frameOfReferenceUid + ") and " +
                          item.label + " (FrameOfReferenceUID " + item.frameOfReferenceUid +
                          ") are in different frames of reference";
    if (!allowDifferent)
      throw GeometryMismatchError(message +
                                  ": their coordinates cannot be compared (override only if you know the spaces "
                                  "agree)");
    warnings.push_back(message + "; combined anyway, as asked");
  }
  return warnings;
}

Bounds3 worldBounds(const Grid& grid) {
  Bounds3 cells = grid.voxelBounds();
  Bounds3 out{{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
  for (int corner = 0; corner < 8; ++corner) {
    Vec3 ijk{corner & 1 ? cells.hi.x : cells.lo.x, corner & 2 ? cells.hi.y : cells.lo.y,
             corner & 4 ? cells.hi.z : cells.lo.z};
    Vec3 p = grid.worldFromVoxel(ijk);
    out.lo = {std::min(out.lo.x, p.x), std::min(out.lo.y, p.y), std::min(out.lo.z, p.z)};
    out.hi = {std::max(out.hi.x, p.x), std::max(out.hi.y, p.y), std::max(out.hi.z, p.z)};
  }
  return out;
}

void checkGridsOverlap(const Grid& dose, const Grid& image, const std::string& doseLabel,
                       const std::string& imageLabel) {
  Bounds3 a = worldBounds(dose), b = worldBounds(image);
  bool overlap = a.lo.x < b.hi.x && b.lo.x < a.hi.x && a.lo.y < b.hi.y && b.lo.y < a.hi.y && a.lo.z < b.hi.z &&
                 b.lo.z < a.hi.z;
  if (!overlap)
    throw GeometryMismatchError("the " + doseLabel + " grid (" + describe(a) + ") does not overlap the " +
                                imageLabel + " grid (" + describe(b) +
                                "), world coordinates LPS: another patient, frame of reference or a wrong origin?");
}

}  // namespace tilecast
