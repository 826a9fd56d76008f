// RT structure contours rasterised on a grid: voxel centres inside by the even-odd rule, slice by
// slice, each slice using the contours of the ROI's nearest contour plane.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tilecast/rasterize.hpp"

namespace tilecast {

namespace {

// A contour's points may wander this far off their plane (in slices of the grid) and still be
// taken as planar and parallel to the grid's slices.
constexpr double kPlanarToleranceSlices = 0.05;
constexpr std::size_t kMaxBits = 16;

struct Point2 {
  double i, j;
};

// The closed contours of one ROI that lie in one plane k (voxel index units).
struct Plane {
  double k = 0;
  std::vector<std::vector<Point2>> polygons;
};

std::vector<Plane> planesOf(const Roi& roi, const Grid& grid) {
  Mat3 voxelFromWorld = grid.worldFromVoxelLinear().inverse();
  std::vector<Plane> planes;
  for (std::size_t c = 0; c < roi.contours.size(); ++c) {
    const Contour& contour = roi.contours[c];
    if (contour.kind != Contour::Kind::ClosedPlanar || contour.pointsMm.size() < 3) continue;
    std::vector<Point2> polygon;
    double kMin = INFINITY, kMax = -INFINITY, kSum = 0;
    for (Vec3 p : contour.pointsMm) {
      Vec3 v = voxelFromWorld * (p - grid.originMm);
      polygon.push_back({v.x, v.y});
      kMin = std::min(kMin, v.z);
      kMax = std::max(kMax, v.z);
      kSum += v.z;
    }
    if (kMax - kMin > kPlanarToleranceSlices)
      throw std::invalid_argument("contour " + std::to_string(c) + " of ROI '" + roi.name + "' spans slices " +
                                  std::to_string(kMin) + " to " + std::to_string(kMax) +
                                  " of the grid: it is not parallel to the grid's slices");
    double k = kSum / double(contour.pointsMm.size());
    auto same = std::find_if(planes.begin(), planes.end(),
                             [&](const Plane& p) { return std::abs(p.k - k) <= kPlanarToleranceSlices; });
    if (same == planes.end()) same = planes.insert(planes.end(), Plane{k, {}});
    same->polygons.push_back(std::move(polygon));
  }
  std::sort(planes.begin(), planes.end(), [](const Plane& a, const Plane& b) { return a.k < b.k; });
  return planes;
}

// Half the ROI's typical plane spacing (the median gap), and never less than half a grid slice,
// so a coarse grid still meets every plane and a fine grid has no gaps between planes.
double reachOf(const std::vector<Plane>& planes) {
  std::vector<double> gaps;
  for (std::size_t p = 1; p < planes.size(); ++p) gaps.push_back(planes[p].k - planes[p - 1].k);
  if (gaps.empty()) return 0.5;
  std::nth_element(gaps.begin(), gaps.begin() + std::ptrdiff_t(gaps.size() / 2), gaps.end());
  return 0.5 * std::max(1.0, gaps[gaps.size() / 2]);
}

const Plane* nearestPlane(const std::vector<Plane>& planes, double k, double reach) {
  const Plane* best = nullptr;
  for (const Plane& p : planes)
    if (std::abs(p.k - k) <= reach && (!best || std::abs(p.k - k) < std::abs(best->k - k))) best = &p;
  return best;
}

// Even-odd over all polygons of the plane: a centre (i, j) is inside when a ray towards +i
// crosses the edges an odd number of times. Edges count on the half-open interval
// [min j, max j), so a vertex on the row is counted once and horizontal edges never.
void fillSlice(const Plane& plane, std::int64_t k, std::uint16_t bit, const Grid& grid, std::span<std::uint16_t> mask) {
  std::int64_t nx = grid.dims[0], ny = grid.dims[1];
  double jMin = INFINITY, jMax = -INFINITY;
  for (const auto& poly : plane.polygons)
    for (const Point2& p : poly) jMin = std::min(jMin, p.j), jMax = std::max(jMax, p.j);
  std::int64_t j0 = std::max<std::int64_t>(0, std::int64_t(std::ceil(jMin)));
  std::int64_t j1 = std::min<std::int64_t>(ny - 1, std::int64_t(std::floor(jMax)));
  std::vector<double> crossings;
  for (std::int64_t j = j0; j <= j1; ++j) {
    crossings.clear();
    double y = double(j);
    for (const auto& poly : plane.polygons)
      for (std::size_t e = 0; e < poly.size(); ++e) {
        Point2 a = poly[e], b = poly[(e + 1) % poly.size()];
        if ((a.j <= y && y < b.j) || (b.j <= y && y < a.j))
          crossings.push_back(a.i + (y - a.j) * (b.i - a.i) / (b.j - a.j));
      }
    std::sort(crossings.begin(), crossings.end());
    // Centres i with x0 <= i < x1 lie inside the span between a pair of crossings.
    for (std::size_t c = 0; c + 1 < crossings.size(); c += 2) {
      std::int64_t i0 = std::max<std::int64_t>(0, std::int64_t(std::ceil(crossings[c])));
      std::int64_t i1 = std::min<std::int64_t>(nx, std::int64_t(std::ceil(crossings[c + 1])));
      std::uint16_t* row = mask.data() + std::size_t((k * ny + j) * nx);
      for (std::int64_t i = i0; i < i1; ++i) row[i] = std::uint16_t(row[i] | bit);
    }
  }
}

void rasterizeRoi(const Roi& roi, std::uint16_t bit, const Grid& grid, std::span<std::uint16_t> mask) {
  std::vector<Plane> planes = planesOf(roi, grid);
  if (planes.empty()) return;
  double reach = reachOf(planes);
  for (std::int64_t k = 0; k < grid.dims[2]; ++k)
    if (const Plane* plane = nearestPlane(planes, double(k), reach)) fillSlice(*plane, k, bit, grid, mask);
}

}  // namespace

Volume rasterizeStructures(const StructureSet& set, const Grid& grid, std::span<const std::size_t> roiIndices) {
  std::vector<std::size_t> indices(roiIndices.begin(), roiIndices.end());
  if (indices.empty())
    for (std::size_t i = 0; i < set.rois.size(); ++i) indices.push_back(i);
  if (indices.size() > kMaxBits)
    throw std::invalid_argument(set.file + " holds " + std::to_string(indices.size()) +
                                " ROIs but a u16 mask has 16 bits; choose at most 16 of: " + describeRois(set));
  Volume mask(grid, VoxelType::U16);
  std::span<std::uint16_t> bits = mask.voxels<std::uint16_t>();
  for (std::size_t b = 0; b < indices.size(); ++b) {
    if (indices[b] >= set.rois.size())
      throw std::invalid_argument("ROI index " + std::to_string(indices[b]) + " is out of range");
    const Roi& roi = set.rois[indices[b]];
    rasterizeRoi(roi, std::uint16_t(1u << b), grid, bits);
    mask.metadata.notes.push_back("bit " + std::to_string(b) + ": " + roi.name);
  }
  mask.updateRange();
  mask.name = set.file;
  mask.metadata.modality = "RTSTRUCT";
  mask.metadata.frameOfReferenceUid = set.frameOfReferenceUid;
  mask.metadata.units = "bitmask";
  return mask;
}

}  // namespace tilecast
