// DICOM image series: slices written by the test with GDCM (geometry, rescale, compressed
// transfer syntaxes, malformed files), and the real MR series in the shared data.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>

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

// The preamble and the meta group of `b` in implicit VR (as old GE files have it), its group
// length counting the group as written; `versionLength` replaces what (0002,0001) declares.
std::string implicitMeta(const std::string& b, const MetaLayout& meta,
                         std::optional<std::uint32_t> versionLength = {}) {
  REQUIRE(meta.elements.begin()->first == 0x0000);
  std::string out = b.substr(0, 132);
  for (const auto& [element, e] : meta.elements) {
    std::string head(8, '\0');
    put16(head, 0, 0x0002), put16(head, 2, element);
    put32(head, 4, element == 0x0001 && versionLength ? *versionLength : e.length);
    out += head + b.substr(e.offset + e.header, e.length);
  }
  put32(out, 132 + 8, std::uint32_t(out.size() - 132 - 12));
  return out;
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
  cases.push_back({"an implicit-VR group with a value longer than the file",
                   implicitMeta(original, meta, 0x7FFFFFF0u) + original.substr(meta.end),
                   {"FileMetaInformationVersion (0002,0001)", "remain in the file"}});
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

namespace {

// Elements, items and delimiters written byte by byte (little endian) in the encoding of the
// file they go into, with whatever lengths a test declares.
struct RawElements {
  bool explicitVr = true;
  std::string bytes;

  RawElements& element(std::uint16_t group, std::uint16_t element, const std::string& vr, std::uint32_t length,
                       const std::string& value = "") {
    std::string h(4, '\0');
    put16(h, 0, group), put16(h, 2, element);
    const bool vl32 = vr == "OB" || vr == "OW" || vr == "UN" || vr == "UT" || vr == "SQ";
    if (!explicitVr) {
      h.resize(8), put32(h, 4, length);
    } else if (vl32) {
      h += vr + std::string(6, '\0'), put32(h, 8, length);
    } else {
      h += vr + std::string(2, '\0'), put16(h, 6, std::uint16_t(length));
    }
    bytes += h + value;
    return *this;
  }
  RawElements& tag(std::uint16_t element, std::uint32_t length) {  // an item or a delimiter
    std::string h(8, '\0');
    put16(h, 0, 0xFFFE), put16(h, 2, element), put32(h, 4, length);
    bytes += h;
    return *this;
  }
  RawElements& item(std::uint32_t length) { return tag(0xE000, length); }
  RawElements& itemEnd() { return tag(0xE00D, 0); }
  RawElements& sequenceEnd() { return tag(0xE0DD, 0); }
};

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;

// A slice without pixels written by GDCM in `ts`, and how the tests' elements are encoded in it.
std::string sliceWithoutPixels(const TempDir& dir, gdcm::TransferSyntax::TSType ts) {
  dicomtest::Slice slice;
  slice.omit.insert({0x7FE0, 0x0010});
  slice.write(dir / "base.dcm", ts);
  return readFile(dir / "base.dcm");
}

// Where GDCM wrote the PixelData element of a file of one slice (its last element).
std::size_t pixelDataOffset(const std::string& b, bool explicitVr) {
  const std::size_t at = b.rfind(std::string("\xE0\x7F\x10\x00", 4));
  REQUIRE(at != std::string::npos);
  REQUIRE(b.size() - at == (explicitVr ? 12u : 8u) + 4 * 3 * 2);
  return at;
}

}  // namespace

// Debian's GDCM allocates and zeroes the length an element declares before it finds the file too
// short (the fuzz finding: 1.7 GB for a 2 KB RTDOSE). The walk before it refuses each such length,
// naming the file, the element (inside its sequences), its byte offset and the bytes available.
TEST_CASE("an element, item or fragment longer than what holds it is refused naming file, tag and offset",
          "[io][dicom]") {
  TempDir dir;
  const std::string implicitBase = sliceWithoutPixels(dir, gdcm::TransferSyntax::ImplicitVRLittleEndian);
  const std::string explicitBase = sliceWithoutPixels(dir, gdcm::TransferSyntax::ExplicitVRLittleEndian);
  struct Case {
    const char* what;
    bool explicitVr;
    RawElements tail;
    std::vector<std::string> expected;  // besides the file's name
  };
  auto raw = [](bool explicitVr) { return RawElements{explicitVr, {}}; };
  const std::string at = "(at byte ";
  std::vector<Case> cases;
  cases.push_back({"implicit VR, past the end of the file (the fuzz finding)", false,
                   raw(false).element(0x2D20, 0x702D, "", 1702130785, "abcd"),
                   {"(2D20,702D)", "declares 1702130785 bytes " + at + std::to_string(implicitBase.size()) + ")",
                    "but only 4 remain in the file"}});
  cases.push_back({"explicit VR, past the end of the file", true,
                   raw(true).element(0x0042, 0x0011, "OB", 0x7FFFFFF0, "abcdef"),
                   {"EncapsulatedDocument (0042,0011)", "declares 2147483632 bytes " + at +
                                                             std::to_string(explicitBase.size()) + ")",
                    "but only 6 remain in the file"}});
  cases.push_back({"inside a defined-length item of a defined-length sequence", true,
                   raw(true)
                       .element(0x0008, 0x1140, "SQ", 20)
                       .item(12)
                       .element(0x0008, 0x1150, "UI", 60, std::string("1.2\0", 4))
                       .element(0x0042, 0x0010, "ST", 80, std::string(80, ' ')),
                   {"ReferencedImageSequence (0008,1140)[0] > ReferencedSOPClassUID (0008,1150)",
                    "declares 60 bytes " + at + std::to_string(explicitBase.size() + 20) + ")",
                    "but only 4 remain in its item (ends at byte"}});
  cases.push_back({"an item longer than its defined-length sequence", true,
                   raw(true)
                       .element(0x0008, 0x1140, "SQ", 20)
                       .item(100)
                       .element(0x0008, 0x1150, "UI", 4, std::string("1.2\0", 4))
                       .element(0x0042, 0x0010, "ST", 80, std::string(80, ' ')),
                   {"ReferencedImageSequence (0008,1140)[0]", "declares 100 bytes", "but only 12 remain in its sequence"}});
  cases.push_back({"inside an undefined-length item of an undefined-length sequence (implicit VR)", false,
                   raw(false)
                       .element(0x0008, 0x1140, "", kUndefined)
                       .item(kUndefined)
                       .element(0x0008, 0x1150, "", 0x7FFFFFF0, std::string("1.2\0", 4)),
                   {"ReferencedImageSequence (0008,1140)[0] > ReferencedSOPClassUID (0008,1150)",
                    "declares 2147483632 bytes", "but only 4 remain in the file"}});
  cases.push_back({"a second item of an undefined-length sequence, explicit VR", true,
                   raw(true)
                       .element(0x0008, 0x1140, "SQ", kUndefined)
                       .item(kUndefined)
                       .itemEnd()
                       .item(0x10000000),
                   {"ReferencedImageSequence (0008,1140)[1]", "declares 268435456 bytes", "remain in the file"}});
  cases.push_back({"a huge encapsulated pixel data fragment", true,
                   raw(true)
                       .element(0x7FE0, 0x0010, "OB", kUndefined)
                       .item(0)
                       .item(0x7FFFFFF0)
                       .element(0x0008, 0x0000, "UL", 4, "abcd"),
                   {"PixelData (7FE0,0010) fragment 1", "declares 2147483632 bytes", "but only 12 remain in the file"}});
  {
    RawElements deep = raw(false);
    for (int level = 0; level < 40; ++level) deep.element(0x0008, 0x1140, "", kUndefined).item(kUndefined);
    cases.push_back({"sequences nested 40 deep", false, deep,
                     {"ReferencedImageSequence (0008,1140)[0] > ReferencedImageSequence (0008,1140)",
                      "is nested 33 sequences deep", "more than the 32"}});
  }
  cases.push_back({"an undefined length on a value that is no sequence (GDCM asserts)", true,
                   raw(true).element(0x0042, 0x0011, "OB", kUndefined, std::string(16, '\0')),
                   {"EncapsulatedDocument (0042,0011)", "has an undefined length", "with VR OB"}});
  cases.push_back({"an item outside any sequence (GDCM asserts in implicit VR)", false, raw(false).item(0),
                   {"(FFFE,E000)", "where a data element belongs"}});

  for (const Case& c : cases) {
    INFO(c.what);
    TempDir folder;
    const fs::path file = folder / "bad.dcm";
    writeFile(file, (c.explicitVr ? explicitBase : implicitBase) + c.tail.bytes);
    const std::string message = errorOf([&] { loadVolume(file); });
    CHECK_THAT(message, Contains(file.string() + ":"));
    for (const std::string& e : c.expected) CHECK_THAT(message, Contains(e));
    // Found in a folder it is the same error, not a file skipped.
    CHECK_THAT(errorOf([&] { loadVolume(folder.path); }), Contains(c.expected.front()));
  }
}

TEST_CASE("sequences and items of defined and undefined length, UN sequences and fragments load", "[io][dicom]") {
  for (const bool explicitVr : {true, false}) {
    INFO((explicitVr ? "explicit VR" : "implicit VR"));
    TempDir dir;
    dicomtest::Slice slice;
    slice.values = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    slice.write(dir / "plain.dcm",
                explicitVr ? gdcm::TransferSyntax::ExplicitVRLittleEndian : gdcm::TransferSyntax::ImplicitVRLittleEndian);
    const std::string plain = readFile(dir / "plain.dcm");
    const std::size_t pixels = pixelDataOffset(plain, explicitVr);
    // Before PixelData, in tag order: a defined-length sequence of a defined-length item and an
    // undefined-length one holding an undefined-length sequence, an empty defined-length
    // sequence, and a private sequence (explicit VR: UN of undefined length, items implicit).
    RawElements inner{explicitVr, {}};
    inner.element(0x0040, 0x0009, "SH", 6, "STEP02");
    RawElements s{explicitVr, {}};
    const std::uint32_t firstItem = 8 + 6;
    const std::uint32_t nested = (explicitVr ? 12 : 8) + 8 + std::uint32_t(inner.bytes.size()) + 8 + 8;
    s.element(0x0040, 0x0275, "SQ", 8 + firstItem + 8 + std::uint32_t(inner.bytes.size()) + nested + 8)
        .item(firstItem)
        .element(0x0040, 0x0009, "SH", 6, "STEP01")
        .item(kUndefined);
    s.bytes += inner.bytes;
    s.element(0x0040, 0x0275, "SQ", kUndefined).item(kUndefined);
    s.bytes += inner.bytes;
    s.itemEnd().sequenceEnd().itemEnd();
    s.element(0x0040, 0x0340, "SQ", 0);
    s.element(0x0041, 0x0010, "LO", 6, "TILECA");
    s.element(0x0041, 0x1010, explicitVr ? "UN" : "", kUndefined).item(kUndefined);
    RawElements implicitInner{false, {}};
    implicitInner.element(0x0041, 0x1011, "", 4, "abcd");
    s.bytes += implicitInner.bytes;
    s.itemEnd().sequenceEnd();
    const fs::path file = dir / "sequences.dcm";
    writeFile(file, plain.substr(0, pixels) + s.bytes + plain.substr(pixels));
    const Volume reference = loadVolume(dir / "plain.dcm");
    Volume v;
    REQUIRE_NOTHROW(v = loadVolume(file));
    REQUIRE(v.bytes().size() == reference.bytes().size());
    CHECK(std::equal(v.bytes().begin(), v.bytes().end(), reference.bytes().begin()));
  }
}

TEST_CASE("a deflated data set is refused: its lengths cannot be checked before GDCM inflates it", "[io][dicom]") {
  TempDir dir;
  dicomtest::Slice{}.write(dir / "good.dcm");
  std::string b = readFile(dir / "good.dcm");
  const MetaLayout meta = metaLayout(b);
  const auto ts = meta.elements.at(0x0010);
  const std::string deflated("1.2.840.10008.1.2.1.99");
  b.replace(ts.offset + ts.header, ts.length, deflated);
  put16(b, ts.offset + 6, std::uint16_t(deflated.size()));
  writeFile(dir / "deflated.dcm", b);
  const std::string message = errorOf([&] { loadVolume(dir / "deflated.dcm"); });
  CHECK_THAT(message, Contains("deflated.dcm") && Contains("TransferSyntaxUID (0002,0010)") &&
                          Contains("Deflated Explicit VR Little Endian") && Contains("not supported"));
}

// Old GE files encode the meta group in implicit VR: GDCM counts its length as explicit VR (4
// bytes more for the OB version element), which once made such a file look 4 bytes truncated.
TEST_CASE("a file whose File Meta group is implicit VR loads with all its pixels", "[io][dicom]") {
  TempDir dir;
  dicomtest::Slice slice;
  slice.values = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  slice.write(dir / "explicit.dcm");
  const std::string original = readFile(dir / "explicit.dcm");
  const MetaLayout meta = metaLayout(original);
  writeFile(dir / "implicit-meta.dcm", implicitMeta(original, meta) + original.substr(meta.end));
  const Volume reference = loadVolume(dir / "explicit.dcm");
  Volume v;
  REQUIRE_NOTHROW(v = loadVolume(dir / "implicit-meta.dcm"));
  REQUIRE(v.bytes().size() == reference.bytes().size());
  CHECK(std::equal(v.bytes().begin(), v.bytes().end(), reference.bytes().begin()));
}
