// DICOM image series: slices written by the test with GDCM (geometry, rescale, compressed
// transfer syntaxes, malformed files), and the real MR series in the shared data.
#include <catch2/catch.hpp>

#include <cmath>

#include "dicom_test_util.hpp"
#include "tilecast/volume_io.hpp"

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;
using dicomtest::Slice;
using dicomtest::TempDir;

namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// n slices of a series along `normal` from `origin`, slice k filled with 1000 + 10k, written in
// reverse file-name order so that only the positions can sort them.
std::vector<Slice> series(int n, Vec3 origin, Vec3 row, Vec3 col, double gapMm) {
  std::vector<Slice> out;
  Vec3 normal = normalize(cross(row, col));
  for (int k = 0; k < n; ++k) {
    Slice s;
    s.rowDirection = row;
    s.columnDirection = col;
    s.positionMm = origin + normal * (gapMm * k);
    s.fill = std::uint16_t(1000 + 10 * k);
    s.instance = k + 1;
    s.sliceThicknessMm = 3.0;  // deliberately not the spacing
    out.push_back(s);
  }
  return out;
}

void writeAll(const std::vector<Slice>& slices, const TempDir& dir) {
  for (std::size_t k = 0; k < slices.size(); ++k)
    slices[k].write(dir / ("im" + std::to_string(slices.size() - k) + ".dcm"));
}

}  // namespace

TEST_CASE("a DICOM series is sorted by position along the normal, spaced by the positions, in LPS",
          "[io][dicom]") {
  TempDir dir;
  // An oblique series: rows along (cos 30°, sin 30°, 0), 2.5 mm apart along the normal.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  Vec3 row{c, s, 0}, col{-s, c, 0}, origin{-10, 20, -30};
  writeAll(series(5, origin, row, col, 2.5), dir);
  Volume v = loadVolume(dir.path);
  const Grid& g = v.grid();
  CHECK(g.dims == std::array<std::int64_t, 3>{3, 4, 5});
  // PixelSpacing is (between rows, between columns) = (0.5, 0.75): x steps 0.75, y 0.5.
  CHECK(g.spacingMm.x == Approx(0.75));
  CHECK(g.spacingMm.y == Approx(0.5));
  CHECK(g.spacingMm.z == Approx(2.5));  // from the positions, not SliceThickness (3)
  CHECK(g.hasPatientSpace);
  for (int a = 0; a < 3; ++a) {
    CHECK(g.originMm[a] == Approx(origin[a]).margin(1e-6));
    CHECK(g.direction.column(0)[a] == Approx(row[a]).margin(1e-6));
    CHECK(g.direction.column(1)[a] == Approx(col[a]).margin(1e-6));
  }
  CHECK(g.direction.column(2).z == Approx(1));
  // Slice k holds stored 1000 + 10k; the intercept -1024 makes it -24 + 10k, in i16, as HU.
  CHECK(v.type() == VoxelType::I16);
  for (int k = 0; k < 5; ++k) CHECK(v.value(1, 2, k) == -24 + 10 * k);
  CHECK(v.metadata.modality == "CT");
  CHECK(v.metadata.units == "HU");
  CHECK(v.metadata.seriesUid == "1.2.3.4");
  CHECK(v.metadata.frameOfReferenceUid == "1.2.3.9");
  bool notedThickness = false;
  for (const auto& n : v.metadata.notes)
    notedThickness = notedThickness || n.find("SliceThickness") != std::string::npos;
  CHECK(notedThickness);
}

TEST_CASE("a fractional rescale slope gives f32 voxels, no rescale keeps the stored type", "[io][dicom]") {
  TempDir a, b;
  auto slices = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
  for (auto& s : slices) s.slope = 0.5, s.intercept = 1;
  writeAll(slices, a);
  Volume f = loadVolume(a.path);
  CHECK(f.type() == VoxelType::F32);
  CHECK(f.value(0, 0, 2) == Approx(0.5 * 1020 + 1));
  for (auto& s : slices) s.slope.reset(), s.intercept.reset(), s.modality = "MR";
  writeAll(slices, b);
  Volume u = loadVolume(b.path);
  CHECK(u.type() == VoxelType::U16);
  CHECK(u.value(0, 0, 1) == 1010);
  CHECK(u.metadata.units.empty());
}

TEST_CASE("compressed transfer syntaxes decode to the same voxels as the uncompressed series", "[io][dicom]") {
  TempDir plain;
  auto slices = series(3, {5, 6, 7}, {1, 0, 0}, {0, 1, 0}, 1.25);
  for (std::size_t k = 0; k < slices.size(); ++k) {
    slices[k].rows = 16, slices[k].columns = 12;
    slices[k].values.resize(16 * 12);
    for (std::size_t i = 0; i < slices[k].values.size(); ++i)
      slices[k].values[i] = std::uint16_t((i * 37 + k * 101) % 4000);
  }
  writeAll(slices, plain);
  Volume reference = loadVolume(plain.path);
  const std::pair<gdcm::TransferSyntax::TSType, const char*> codecs[] = {
      {gdcm::TransferSyntax::JPEGLosslessProcess14_1, "JPEG lossless"},
      {gdcm::TransferSyntax::JPEG2000Lossless, "JPEG 2000 lossless"},
      {gdcm::TransferSyntax::JPEGLSLossless, "JPEG-LS lossless"},
      {gdcm::TransferSyntax::RLELossless, "RLE"},
      {gdcm::TransferSyntax::ExplicitVRBigEndian, "explicit big endian"}};
  for (auto [ts, name] : codecs) {
    INFO(name);
    TempDir coded;
    for (const auto& e : fs::directory_iterator(plain.path))
      dicomtest::recode(e.path(), coded / e.path().filename().string(), ts);
    Volume v = loadVolume(coded.path);
    REQUIRE(v.grid().dims == reference.grid().dims);
    REQUIRE(v.type() == reference.type());
    CHECK(std::equal(v.bytes().begin(), v.bytes().end(), reference.bytes().begin()));
  }
}

TEST_CASE("a folder of two series lists both and loads the one chosen by UID", "[io][dicom]") {
  TempDir dir;
  auto ct = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
  auto mr = series(4, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 3);
  for (auto& s : mr) s.seriesUid = "1.2.3.77", s.modality = "MR", s.description = "T1", s.instance += 10;
  for (std::size_t k = 0; k < ct.size(); ++k) ct[k].write(dir / ("ct" + std::to_string(k) + ".dcm"));
  for (std::size_t k = 0; k < mr.size(); ++k) mr[k].write(dir / ("mr" + std::to_string(k) + ".dcm"));
  std::vector<DicomSeriesInfo> list = listDicomSeries(dir.path);
  REQUIRE(list.size() == 2);
  CHECK(list[0].uid == "1.2.3.4");
  CHECK(list[0].modality == "CT");
  CHECK(list[0].slices == 3);
  CHECK(list[1].uid == "1.2.3.77");
  CHECK(list[1].description == "T1");
  CHECK(list[1].slices == 4);
  std::string error = errorOf([&] { loadVolume(dir.path); });
  CHECK_THAT(error, Contains("SeriesInstanceUID") && Contains("2 series") && Contains("1.2.3.4") &&
                        Contains("1.2.3.77") && Contains("MR"));
  LoadOptions options;
  options.seriesUid = "1.2.3.77";
  Volume v = loadVolume(dir.path, options);
  CHECK(v.grid().dims[2] == 4);
  CHECK(v.grid().spacingMm.z == Approx(3));
  options.seriesUid = "9.9";
  CHECK_THAT(errorOf([&] { loadVolume(dir.path, options); }), Contains("no series '9.9'"));
}

TEST_CASE("non-uniform spacing, gantry tilt and mixed slices are refused naming file and tag", "[io][dicom]") {
  SECTION("a missing slice") {
    TempDir dir;
    auto s = series(5, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    s.erase(s.begin() + 2);
    writeAll(s, dir);
    CHECK_THAT(errorOf([&] { loadVolume(dir.path); }),
               Contains("ImagePositionPatient (0020,0032)") && Contains("non-uniform slice spacing"));
  }
  SECTION("a gantry tilt") {
    TempDir dir;
    auto s = series(4, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    for (int k = 0; k < 4; ++k) s[std::size_t(k)].positionMm.y = 0.35 * k;  // 10° tilt
    writeAll(s, dir);
    CHECK_THAT(errorOf([&] { loadVolume(dir.path); }),
               Contains(".dcm") && Contains("ImagePositionPatient") && Contains("gantry tilt"));
  }
  SECTION("two slices at one position") {
    TempDir dir;
    auto s = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    s[2].positionMm = s[1].positionMm;
    writeAll(s, dir);
    CHECK_THAT(errorOf([&] { loadVolume(dir.path); }), Contains("same position"));
  }
  SECTION("mixed sizes and orientations") {
    TempDir a, b;
    auto s = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    s[1].rows = 5;
    writeAll(s, a);
    CHECK_THAT(errorOf([&] { loadVolume(a.path); }), Contains("Rows (0028,0010)") && Contains("mixed"));
    s[1].rows = 4;
    s[1].rowDirection = {0, 1, 0}, s[1].columnDirection = {1, 0, 0};
    writeAll(s, b);
    CHECK_THAT(errorOf([&] { loadVolume(b.path); }), Contains("ImageOrientationPatient (0020,0037)"));
  }
}

TEST_CASE("missing tags and truncated pixel data are refused naming file and tag", "[io][dicom]") {
  const std::pair<std::pair<std::uint16_t, std::uint16_t>, const char*> required[] = {
      {{0x0028, 0x0010}, "Rows (0028,0010)"},
      {{0x0020, 0x0032}, "ImagePositionPatient (0020,0032)"},
      {{0x0020, 0x0037}, "ImageOrientationPatient (0020,0037)"},
      {{0x0028, 0x0100}, "BitsAllocated (0028,0100)"},
      {{0x7FE0, 0x0010}, "PixelData (7FE0,0010)"}};
  for (const auto& [tag, name] : required) {
    TempDir dir;
    auto s = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
    s[1].omit.insert(tag);
    writeAll(s, dir);  // slice 1 is im2.dcm
    INFO(name);
    CHECK_THAT(errorOf([&] { loadVolume(dir.path); }), Contains("im2.dcm") && Contains(name));
  }
  TempDir dir;
  auto s = series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2);
  for (auto& slice : s) slice.rows = 64, slice.columns = 64;
  writeAll(s, dir);
  dicomtest::truncateFile(dir / "im2.dcm", fs::file_size(dir / "im2.dcm") - 100);
  CHECK_THAT(errorOf([&] { loadVolume(dir.path); }), Contains("im2.dcm") && Contains("PixelData (7FE0,0010)"));
}

TEST_CASE("a series larger than maxBytes is refused before its pixels are read", "[io][dicom]") {
  TempDir dir;
  writeAll(series(3, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2), dir);
  LoadOptions options;
  options.maxBytes = 50;  // 3 slices of 3×4 u16 are 72 bytes
  CHECK_THAT(errorOf([&] { loadVolume(dir.path, options); }), Contains("limit of 50"));
}

TEST_CASE("the shared MR series loads with the geometry its files state", "[io][dicom][data]") {
  fs::path dir = fs::path(TILECAST_SHARED_DATA) / "mr-dicom-series" / "dicom";
  if (!fs::is_directory(dir)) {
    WARN("skipped: " << dir << " not found");
    return;
  }
  Volume v = loadVolume(dir);
  const Grid& g = v.grid();
  // From gdcmdump of 1-001.dcm and 1-120.dcm: Rows = Columns = 512, PixelSpacing
  // 0.41015625\0.41015625, IPP (-106.32680907019, -123.07443807356, -92.000669002533) for the
  // first slice and z 86.499330997467 for the last, so (86.4993... + 92.0006...) / 119 = 1.5 mm;
  // IOP 1\-2.051034e-10\0\2.051034e-10\1\0; BitsStored 12, no rescale: u16 0..1826 (SOURCE.txt).
  CHECK(g.dims == std::array<std::int64_t, 3>{512, 512, 120});
  CHECK(g.spacingMm.x == Approx(0.41015625));
  CHECK(g.spacingMm.y == Approx(0.41015625));
  CHECK(g.spacingMm.z == Approx(1.5).epsilon(1e-9));
  CHECK(g.originMm.x == Approx(-106.32680907019));
  CHECK(g.originMm.y == Approx(-123.07443807356));
  CHECK(g.originMm.z == Approx(-92.000669002533));
  CHECK(g.worldFromVoxel({0, 0, 119}).z == Approx(86.499330997467));
  CHECK(g.direction.column(0).x == Approx(1));
  CHECK(g.direction.column(0).y == Approx(-2.051034e-10).margin(1e-12));
  CHECK(g.direction.column(2).z == Approx(1));
  CHECK(v.type() == VoxelType::U16);
  CHECK(v.range().lo == 0);
  CHECK(v.range().hi == 1826);
  CHECK(v.metadata.modality == "MR");
  CHECK(v.metadata.seriesUid == "1.3.6.1.4.1.14519.5.2.1.149357697745643823053302398129943470751");
}
