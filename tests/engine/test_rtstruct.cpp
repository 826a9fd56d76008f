// RT structure sets: parsing the shared RTSTRUCT (no preamble), rasterising contours by the
// even-odd rule with counts worked out by hand, and the frame-of-reference and overlap checks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>

#include "tilecast/frame_of_reference.hpp"
#include "tilecast/rasterize.hpp"
#include "tilecast/rt_struct.hpp"
#include "tilecast/volume_io.hpp"
#include "../error_text.hpp"

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;

using tilecast::test::errorOf;

namespace {
fs::path rtDir() { return fs::path(TILECAST_SHARED_DATA) / "dicom-rt"; }

Contour square(double x0, double y0, double x1, double y1, double z) {
  return {Contour::Kind::ClosedPlanar, {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}}};
}

std::int64_t countBit(const Volume& mask, int bit) {
  auto v = mask.voxels<std::uint16_t>();
  return std::count_if(v.begin(), v.end(), [&](std::uint16_t x) { return (x >> bit) & 1; });
}

Grid unitGrid(std::array<std::int64_t, 3> dims, Vec3 origin) {
  Grid g;
  g.dims = dims;
  g.originMm = origin;
  g.hasPatientSpace = true;
  return g;
}

}  // namespace

TEST_CASE("the shared RTSTRUCT without a preamble parses into its three ROIs", "[io][dicom][rtstruct][data]") {
  if (!fs::exists(rtDir() / "rtstruct.dcm")) {
    WARN("skipped: " << rtDir() << " not found");
    return;
  }
  // gdcmdump: ROIs 1 patient, 2 Isocenter 1, 3 Isocenter 2; patient has three CLOSED_PLANAR
  // rectangles x -200..200, y -150..150 at z -200, -190, -180 and colour 220\160\120; the
  // isocentres are one POINT each; all in frame of reference ...2010020400001.2.
  StructureSet set = loadRtStruct(rtDir() / "rtstruct.dcm");
  REQUIRE(set.rois.size() == 3);
  CHECK(set.frameOfReferenceUid == "1.2.826.0.1.3680043.8.498.2010020400001.2");
  CHECK(set.rois[0].name == "patient");
  CHECK(set.rois[0].number == 1);
  CHECK(set.rois[1].name == "Isocenter 1");
  CHECK(set.rois[2].name == "Isocenter 2");
  CHECK(set.rois[0].colour == std::array<std::uint8_t, 3>{220, 160, 120});
  REQUIRE(set.rois[0].contours.size() == 3);
  CHECK(set.rois[0].contours[0].pointsMm.size() == 5);
  CHECK(set.rois[0].contours[1].pointsMm.size() == 6);
  CHECK(set.rois[0].contours[2].pointsMm[0].z == -180);
  CHECK(set.rois[1].contours[0].kind == Contour::Kind::Point);

  // On a 10 mm grid whose centres sit 5 mm inside the rectangle: 40 × 30 centres inside per
  // slice (x -195..195, y -145..145), on the three contoured slices only (k = 0, 1, 2).
  Grid grid = unitGrid({50, 40, 6}, {-195, -145, -200});
  grid.spacingMm = {10, 10, 10};
  Volume mask = rasterizeStructures(set, grid);
  CHECK(countBit(mask, 0) == 40 * 30 * 3);
  CHECK(countBit(mask, 1) == 0);  // a POINT marks nothing
  CHECK(mask.metadata.frameOfReferenceUid == set.frameOfReferenceUid);
  CHECK(mask.metadata.notes[0] == "bit 0: patient");
  CHECK(mask.value(0, 0, 0) == 1);
  CHECK(mask.value(40, 0, 0) == 0);
  CHECK(mask.value(0, 0, 3) == 0);
}

TEST_CASE("nested contours make a hole by the even-odd rule, tested at voxel centres", "[dicom][rtstruct]") {
  StructureSet set;
  set.file = "synthetic";
  Roi ring;
  ring.name = "ring";
  ring.contours = {square(0, 0, 10, 10, 0), square(3, 3, 7, 7, 0)};
  set.rois.push_back(ring);
  // Centres at 0.5 .. 11.5: 10 × 10 inside the outer square, 4 × 4 of them inside the hole.
  Volume mask = rasterizeStructures(set, unitGrid({12, 12, 1}, {0.5, 0.5, 0}));
  CHECK(countBit(mask, 0) == 100 - 16);
  CHECK(mask.value(4, 4, 0) == 0);  // centre (4.5, 4.5) is in the hole
  CHECK(mask.value(1, 1, 0) == 1);
}

TEST_CASE("each slice takes the nearest contour plane within half the plane spacing", "[dicom][rtstruct]") {
  StructureSet set;
  set.file = "synthetic";
  Roi roi;
  roi.name = "two planes";
  roi.contours = {square(0, 0, 4, 4, 0), square(0, 0, 2, 2, 4)};
  set.rois.push_back(roi);
  // Planes at k = 0 and 4 (gap 4): slices 0..2 take plane 0 (16 centres), 3..6 plane 4 (4
  // centres); slice 7 is more than 2 slices from any plane.
  Volume mask = rasterizeStructures(set, unitGrid({6, 6, 8}, {0.5, 0.5, 0}));
  CHECK(countBit(mask, 0) == 3 * 16 + 4 * 4);
  CHECK(mask.value(0, 0, 7) == 0);
}

TEST_CASE("more than 16 ROIs need a choice, and contours must be parallel to the slices", "[dicom][rtstruct]") {
  StructureSet set;
  set.file = "many.dcm";
  for (int r = 0; r < 17; ++r) {
    Roi roi;
    roi.name = "roi" + std::to_string(r);
    roi.contours = {square(0, 0, 2, 2, 0)};
    set.rois.push_back(roi);
  }
  Grid grid = unitGrid({4, 4, 1}, {0.5, 0.5, 0});
  CHECK_THAT(errorOf([&] { rasterizeStructures(set, grid); }), Contains("17 ROIs") && Contains("roi16"));
  std::vector<std::string> names{"roi16", "roi3"};
  std::vector<std::size_t> chosen = findRois(set, names);
  Volume mask = rasterizeStructures(set, grid, chosen);
  CHECK(mask.metadata.notes[0] == "bit 0: roi16");
  CHECK(countBit(mask, 1) == 4);
  CHECK_THAT(errorOf([&] { findRois(set, std::vector<std::string>{"liver"}); }), Contains("liver"));
  set.rois[0].contours = {{Contour::Kind::ClosedPlanar, {{0, 0, 0}, {2, 0, 0}, {2, 0, 3}}}};
  std::vector<std::size_t> first{0};
  CHECK_THAT(errorOf([&] { rasterizeStructures(set, unitGrid({4, 4, 4}, {0, 0, 0}), first); }),
             Contains("not parallel"));
}

TEST_CASE("objects in different frames of reference are refused unless overridden", "[dicom][frame]") {
  std::vector<FrameOfReferenceItem> items{{"CT", "1.2.3"}, {"dose", "1.2.3"}, {"structures", "1.2.4"}};
  CHECK_THAT(errorOf([&] { checkSameFrameOfReference(items); }),
             Contains("CT (FrameOfReferenceUID 1.2.3)") && Contains("structures (FrameOfReferenceUID 1.2.4)"));
  std::vector<std::string> warnings = checkSameFrameOfReference(items, true);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Contains("combined anyway"));
  items[2].frameOfReferenceUid = "";
  warnings = checkSameFrameOfReference(items);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Contains("structures has no FrameOfReferenceUID"));
}

TEST_CASE("a dose grid that misses the CT grid is refused with both boxes", "[dicom][frame]") {
  Grid ct = unitGrid({10, 10, 10}, {0, 0, 0});
  Grid dose = unitGrid({5, 5, 5}, {4, 4, 4});
  CHECK_NOTHROW(checkGridsOverlap(dose, ct));
  Bounds3 b = worldBounds(ct);
  CHECK(b.lo.x == Approx(-0.5));
  CHECK(b.hi.z == Approx(9.5));
  dose.originMm = {0, 0, 50};
  CHECK_THAT(errorOf([&] { checkGridsOverlap(dose, ct); }), Contains("does not overlap") && Contains("z 49.5..54.5"));
  if (!fs::exists(rtDir() / "CT_small.dcm")) {
    WARN("skipped the shared-data part: " << rtDir() << " not found");
    return;
  }
  // The shared dose (z -761.87..-691.87) and CT slice (z about -75.7) are of different scans.
  Volume rtDose = loadVolume(rtDir() / "rtdose.dcm"), ctSlice = loadVolume(rtDir() / "CT_small.dcm");
  CHECK_THROWS_AS(checkGridsOverlap(rtDose.grid(), ctSlice.grid()), GeometryMismatchError);
  std::vector<FrameOfReferenceItem> both{{"dose", rtDose.metadata.frameOfReferenceUid},
                                         {"CT", ctSlice.metadata.frameOfReferenceUid}};
  CHECK_THROWS_AS(checkSameFrameOfReference(both), GeometryMismatchError);
}
