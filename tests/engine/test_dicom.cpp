// DICOM image series: slices written by the test with GDCM (geometry, rescale, compressed
// transfer syntaxes, malformed files), and the real MR series in the shared data.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>

#include "dicom_test_util.hpp"
#include "tilecast/volume_io.hpp"
#include "../error_text.hpp"

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;
using dicomtest::Slice;
using dicomtest::TempDir;

using tilecast::test::errorOf;

namespace {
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

namespace {

std::string readFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeFile(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
}

void put16(std::string& b, std::size_t at, std::uint16_t v) { b[at] = char(v & 0xFF), b[at + 1] = char(v >> 8); }
void put32(std::string& b, std::size_t at, std::uint32_t v) {
  put16(b, at, std::uint16_t(v)), put16(b, at + 2, std::uint16_t(v >> 16));
}
std::uint16_t get16(const std::string& b, std::size_t at) {
  return std::uint16_t(std::uint8_t(b[at]) | std::uint8_t(b[at + 1]) << 8);
}

// Where each element of an explicit-VR meta group written by GDCM starts, and where the group ends.
struct MetaLayout {
  struct Element {
    std::size_t offset, header;
    std::uint32_t length;
  };
  std::map<std::uint16_t, Element> elements;
  std::size_t end = 0;
};

MetaLayout metaLayout(const std::string& b) {
  REQUIRE(b.compare(128, 4, "DICM") == 0);
  MetaLayout m;
  std::size_t p = 132;
  while (get16(b, p) == 0x0002) {
    std::string vr = b.substr(p + 4, 2);
    bool vl32 = vr == "OB" || vr == "OW" || vr == "UN" || vr == "UT" || vr == "SQ";
    std::size_t header = vl32 ? 12 : 8;
    std::uint32_t length = vl32 ? std::uint32_t(get16(b, p + 8)) | std::uint32_t(get16(b, p + 10)) << 16 : get16(b, p + 6);
    m.elements[get16(b, p + 2)] = {p, header, length};
    p += header + length;
  }
  m.end = p;
  return m;
}

}  // namespace

// GDCM asserts (aborting the process) on these meta groups instead of failing; each must be a
// VolumeError naming the file, the element and what was expected, whether the file is loaded by
// name or found in a folder.
TEST_CASE("a malformed File Meta Information group is refused naming the file and element", "[io][dicom]") {
  TempDir dir;
  const fs::path good = dir / "good.dcm";
  dicomtest::Slice{}.write(good);
  CHECK_NOTHROW(loadVolume(good));
  const std::string original = readFile(good);
  const MetaLayout meta = metaLayout(original);
  REQUIRE(meta.elements.count(0x0001));
  REQUIRE(meta.elements.count(0x0002));
  REQUIRE(meta.elements.count(0x0010));
  const auto version = meta.elements.at(0x0001), sopClass = meta.elements.at(0x0002), ts = meta.elements.at(0x0010);
  REQUIRE(version.header == 12);

  struct Case {
    const char* what;
    std::string bytes;
    std::vector<const char*> expected;
  };
  std::vector<Case> cases;
  auto edited = [&](auto&& edit) {
    std::string b = original;
    edit(b);
    return b;
  };
  // The fuzz finding: (0002,0001) declaring 160 MB in a file of a few hundred bytes.
  cases.push_back({"a value longer than the file",
                   edited([&](std::string& b) { put32(b, version.offset + 8, 0x0A000002); }),
                   {"FileMetaInformationVersion (0002,0001)", "declares a value of 167772162 bytes", "remain in the file"}});
  cases.push_back({"the same without the preamble", cases.back().bytes.substr(132),
                   {"FileMetaInformationVersion (0002,0001)", "remain in the file"}});
  cases.push_back({"an undefined length", edited([&](std::string& b) { put32(b, version.offset + 8, 0xFFFFFFFF); }),
                   {"FileMetaInformationVersion (0002,0001)", "undefined length"}});
  cases.push_back({"a file that ends with the meta group", original.substr(0, meta.end),
                   {"File Meta Information (0002,xxxx)", "expected the data set to follow"}});
  cases.push_back({"a file that ends inside an element's header", original.substr(0, sopClass.offset + 5),
                   {"MediaStorageSOPClassUID (0002,0002)", "ends inside the element's header"}});
  cases.push_back({"a sequence in the group", edited([&](std::string& b) { b.replace(sopClass.offset + 4, 2, "SQ"); }),
                   {"MediaStorageSOPClassUID (0002,0002)", "sequence"}});
  cases.push_back({"no VR in an explicit group",
                   edited([&](std::string& b) { b.replace(sopClass.offset + 4, 2, std::string(2, '\0')); }),
                   {"MediaStorageSOPClassUID (0002,0002)", "not a value representation"}});
  cases.push_back({"an unknown transfer syntax", edited([&](std::string& b) {
                     b.replace(ts.offset + ts.header, ts.length, std::string("1.2.3").append(ts.length - 5, '\0'));
                   }),
                   {"TransferSyntaxUID (0002,0010)", "'1.2.3' is not a transfer syntax"}});
  cases.push_back({"no transfer syntax", edited([&](std::string& b) { put16(b, ts.offset + 2, 0x0011); }),
                   {"TransferSyntaxUID (0002,0010)", "missing"}});
  {
    // The group in implicit VR (as old GE files have it), with the version's length too long.
    std::string implicit = original.substr(0, 132);
    for (const auto& [element, e] : meta.elements) {
      std::string head(8, '\0');
      put16(head, 0, 0x0002), put16(head, 2, element);
      put32(head, 4, element == 0x0001 ? 0x7FFFFFF0u : e.length);
      implicit += head + original.substr(e.offset + e.header, e.length);
    }
    cases.push_back({"an implicit-VR group with a value longer than the file", implicit + original.substr(meta.end),
                     {"FileMetaInformationVersion (0002,0001)", "remain in the file"}});
  }
  {
    // A command element (0000,0000) of implicit VR before explicit-VR data elements.
    std::string b(128, '\0');
    b += "DICM";
    b += std::string("\0\0\0\0\4\0\0\0\0\0\0\0", 12);
    b += original.substr(meta.end);
    cases.push_back({"a leading command element", b, {"command element (0000,0000)"}});
  }

  for (const Case& c : cases) {
    INFO(c.what);
    TempDir folder;
    const fs::path file = folder / "bad.dcm";
    writeFile(file, c.bytes);
    std::string message = errorOf([&] { loadVolume(file); });
    CHECK_THAT(message, Contains("bad.dcm"));
    for (const char* e : c.expected) CHECK_THAT(message, Contains(e));
    if (get16(c.bytes, c.bytes.compare(128, 4, "DICM") == 0 ? 132 : 0) != 0x0002) continue;
    // Found in a folder (without the .dcm name, as slices often are), it is still that error.
    fs::rename(file, folder / "bad");
    message = errorOf([&] { loadVolume(folder.path); });
    CHECK_THAT(message, Contains((folder / "bad").string() + ":"));
    for (const char* e : c.expected) CHECK_THAT(message, Contains(e));
  }
}
