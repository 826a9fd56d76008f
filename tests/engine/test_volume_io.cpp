// Volume loaders and the NRRD writer: round trips, hand-written files of every supported
// flavour, malformed input (each rejected naming file and field), and the shared data sets.
#include <OpenImageIO/imageio.h>
#include <zlib.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include "tilecast/volume_io.hpp"

#ifndef TILECAST_SHARED_DATA
#define TILECAST_SHARED_DATA "../shared/data"
#endif

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;

namespace {

// A fresh directory under the system temp folder, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    std::random_device rd;
    path =
        fs::temp_directory_path() / ("tilecast_io_" + std::to_string(rd()) + "_" + std::to_string(counter++));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path operator/(const std::string& name) const { return path / name; }
};

void writeFile(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

template <class T>
std::string bytesOf(const std::vector<T>& values, bool bigEndian = false) {
  std::string s(values.size() * sizeof(T), '\0');
  std::memcpy(s.data(), values.data(), s.size());
  if (bigEndian)
    for (std::size_t i = 0; i < s.size(); i += sizeof(T))
      std::reverse(s.begin() + long(i), s.begin() + long(i + sizeof(T)));
  return s;
}

std::string gzipOf(const std::string& data) {
  z_stream zs{};
  REQUIRE(deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::string out(deflateBound(&zs, uLong(data.size())) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = uInt(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = uInt(out.size());
  REQUIRE(deflate(&zs, Z_FINISH) == Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

std::string zlibOf(const std::string& data) {
  uLongf size = compressBound(uLong(data.size()));
  std::string out(size, '\0');
  REQUIRE(compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(data.data()),
                    uLong(data.size()), 6) == Z_OK);
  out.resize(size);
  return out;
}

// what() of the VolumeError that f throws; fails the test for anything else.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const VolumeError& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("not a VolumeError: " << e.what());
  }
  FAIL("no exception thrown");
  return {};
}

Volume patterned(VoxelType type, const Grid& grid) {
  Volume v(grid, type);
  for (std::int64_t k = 0; k < grid.dims[2]; ++k)
    for (std::int64_t j = 0; j < grid.dims[1]; ++j)
      for (std::int64_t i = 0; i < grid.dims[0]; ++i) {
        double base = double((i * 7 + j * 13 + k * 31) % 251);
        switch (type) {
          case VoxelType::U8: v.setValue(i, j, k, base); break;
          case VoxelType::I16: v.setValue(i, j, k, base * 131 - 16000); break;
          case VoxelType::U16: v.setValue(i, j, k, base * 261); break;
          case VoxelType::F32: v.setValue(i, j, k, base * 0.37 - 40.1); break;
        }
      }
  if (type == VoxelType::F32) {
    auto f = v.voxels<float>();  // values a lossy writer would mangle
    f[0] = std::numeric_limits<float>::quiet_NaN();
    f[1] = -0.0f;
    f[2] = 1e-40f;
    f[3] = -std::numeric_limits<float>::infinity();
  }
  v.updateRange();
  return v;
}

bool sameBits(const Volume& a, const Volume& b) {
  return a.type() == b.type() && a.bytes().size() == b.bytes().size() &&
         std::memcmp(a.bytes().data(), b.bytes().data(), a.bytes().size()) == 0;
}

void checkVec(Vec3 a, Vec3 b, double tol = 1e-12) {
  CHECK(a.x == Approx(b.x).margin(tol));
  CHECK(a.y == Approx(b.y).margin(tol));
  CHECK(a.z == Approx(b.z).margin(tol));
}

void checkSameGrid(const Grid& a, const Grid& b) {
  CHECK(a.dims == b.dims);
  checkVec(a.spacingMm, b.spacingMm);
  checkVec(a.originMm, b.originMm);
  for (int c = 0; c < 3; ++c) checkVec(a.direction.column(c), b.direction.column(c));
  CHECK(a.hasPatientSpace == b.hasPatientSpace);
}

Mat3 rotationZ(double degrees) {
  double r = degrees * std::numbers::pi / 180, c = std::cos(r), s = std::sin(r);
  return Mat3::fromColumns({c, s, 0}, {-s, c, 0}, {0, 0, 1});
}

const std::vector<std::int16_t> kI16 = {-32768, -1, 0, 1, 255, 256, 1000, 32767, -1234, 4321, 7, -7};

// A 3×2×2 int16 NRRD: `fields` go between the magic line and the data.
std::string nrrdI16(const std::string& fields, bool bigEndian = false) {
  return "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\n" + fields +
         "endian: " + (bigEndian ? "big" : "little") + "\n";
}

void checkI16(const Volume& v) {
  REQUIRE(v.type() == VoxelType::I16);
  REQUIRE(v.grid().dims == std::array<std::int64_t, 3>{3, 2, 2});
  auto got = v.voxels<std::int16_t>();
  CHECK(std::vector<std::int16_t>(got.begin(), got.end()) == kI16);
  CHECK(v.range().lo == -32768);
  CHECK(v.range().hi == 32767);
}

}  // namespace

TEST_CASE("saveNrrd and loadNrrd round trip every native type bit for bit", "[engine][io]") {
  TempDir dir;
  VoxelType type = GENERATE(VoxelType::U8, VoxelType::I16, VoxelType::U16, VoxelType::F32);
  bool gzip = GENERATE(false, true);
  bool detached = GENERATE(false, true);
  int geometry = GENERATE(0, 1, 2);  // plain spacings; oriented, no patient space; patient space
  Grid grid;
  grid.dims = {7, 5, 4};
  grid.spacingMm = {0.5, 1.25, 3};
  if (geometry > 0) {
    grid.originMm = {10, -20.5, 7.25};
    grid.direction = rotationZ(30);
  }
  grid.hasPatientSpace = geometry == 2;
  Volume original = patterned(type, grid);
  fs::path path = dir / (detached ? "vol.nhdr" : "vol.nrrd");
  saveNrrd(original, path, {gzip ? NrrdEncoding::Gzip : NrrdEncoding::Raw, detached});
  if (detached) CHECK(fs::exists(dir / (gzip ? "vol.raw.gz" : "vol.raw")));

  Volume loaded = loadVolume(path);
  CHECK(sameBits(original, loaded));
  checkSameGrid(loaded.grid(), original.grid());
  if (geometry == 0) CHECK(loaded.grid().spacingMm == original.grid().spacingMm);
  CHECK(loaded.name == path.string());
  CHECK(loaded.range().lo == original.range().lo);
  CHECK(loaded.range().hi == original.range().hi);
}

TEST_CASE("NRRD attached, detached, endianness, skips", "[engine][io]") {
  TempDir dir;
  SECTION("attached little-endian with comments, key/values and ignored fields") {
    writeFile(dir / "a.nrrd",
              nrrdI16("# comment\nkinds: domain domain domain\ncenters: cell cell cell\n"
                      "content: test\nunits: mm mm mm\nmodality:=CT\nspacings: 1 2 3\nencoding: raw\n") +
                  "\n" + bytesOf(kI16));
    Volume v = loadNrrd(dir / "a.nrrd");
    checkI16(v);
    CHECK(v.grid().spacingMm == Vec3{1, 2, 3});
    CHECK_FALSE(v.grid().hasPatientSpace);
  }
  SECTION("attached big-endian, CRLF header") {
    std::string h = nrrdI16("encoding: raw\n", true), crlf;
    for (char c : h) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    writeFile(dir / "b.nrrd", crlf + "\r\n" + bytesOf(kI16, true));
    checkI16(loadNrrd(dir / "b.nrrd"));
  }
  SECTION("detached big-endian gzip, with 'datafile' spelling") {
    writeFile(dir / "c.raw.gz", gzipOf(bytesOf(kI16, true)));
    writeFile(dir / "c.nhdr", nrrdI16("encoding: gz\ndatafile: c.raw.gz\n", true));
    checkI16(loadVolume(dir / "c.nhdr"));
  }
  SECTION("attached gzip") {
    writeFile(dir / "d.nrrd", nrrdI16("encoding: gzip\n") + "\n" + gzipOf(bytesOf(kI16)));
    checkI16(loadNrrd(dir / "d.nrrd"));
  }
  SECTION("byte skip on raw data, and on the decompressed gzip stream") {
    writeFile(dir / "e.raw", "JUNKJUNK" + bytesOf(kI16));
    writeFile(dir / "e.nhdr", nrrdI16("encoding: raw\nbyte skip: 8\ndata file: e.raw\n"));
    checkI16(loadNrrd(dir / "e.nhdr"));
    writeFile(dir / "e.raw.gz", gzipOf("0123456789" + bytesOf(kI16)));
    writeFile(dir / "eg.nhdr", nrrdI16("encoding: gzip\nbyte skip: 10\ndata file: e.raw.gz\n"));
    checkI16(loadNrrd(dir / "eg.nhdr"));
  }
  SECTION("byte skip -1: the data are the last bytes") {
    writeFile(dir / "f.raw", std::string(1000, 'x') + bytesOf(kI16));
    writeFile(dir / "f.nhdr", nrrdI16("encoding: raw\nbyte skip: -1\ndata file: f.raw\n"));
    checkI16(loadNrrd(dir / "f.nhdr"));
  }
  SECTION("line skip, then byte skip") {
    writeFile(dir / "g.raw", "first line\nsecond line\nXY" + bytesOf(kI16));
    writeFile(dir / "g.nhdr", nrrdI16("encoding: raw\nline skip: 2\nbyte skip: 2\ndata file: g.raw\n"));
    checkI16(loadNrrd(dir / "g.nhdr"));
  }
  SECTION("ascii encoding") {
    std::string text;
    for (std::int16_t x : kI16) text += std::to_string(x) + (text.size() % 3 ? "\n" : " ");
    writeFile(dir / "h.nrrd", "NRRD0004\ntype: int16\ndimension: 3\nsizes: 3 2 2\nencoding: text\n\n" + text);
    checkI16(loadNrrd(dir / "h.nrrd"));
  }
}

TEST_CASE("NRRD geometry: space directions, RAS to LPS, generic spaces, 2D and 4D", "[engine][io]") {
  TempDir dir;
  std::vector<std::uint8_t> data(24);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = std::uint8_t(i * 10);
  auto write = [&](const std::string& fields, const std::string& sizes = "dimension: 3\nsizes: 4 3 2\n") {
    writeFile(dir / "g.nrrd",
              "NRRD0005\ntype: uchar\n" + sizes + fields + "encoding: raw\n\n" + bytesOf(data));
    return loadNrrd(dir / "g.nrrd");
  };
  SECTION("RAS vectors and origin become LPS") {
    Volume v = write(
        "space: right-anterior-superior\nspace directions: (1.5,0,0) (0,2,0) (0,0,3)\n"
        "space origin: (10,20,30)\n");
    checkVec(v.grid().spacingMm, {1.5, 2, 3});
    checkVec(v.grid().direction.column(0), {-1, 0, 0});
    checkVec(v.grid().direction.column(1), {0, -1, 0});
    checkVec(v.grid().direction.column(2), {0, 0, 1});
    checkVec(v.grid().originMm, {-10, -20, 30});
    CHECK(v.grid().hasPatientSpace);
    CHECK(v.value(3, 2, 1) == 230);
  }
  SECTION("LPS with an oblique direction and spaces inside the vectors") {
    Volume v = write("space: LPS\nspace directions: (0, 2, 0) (-3,0,0) (0,0,0.5)\nspace origin: (1,2,3)\n");
    checkVec(v.grid().spacingMm, {2, 3, 0.5});
    checkVec(v.grid().direction.column(0), {0, 1, 0});
    checkVec(v.grid().direction.column(1), {-1, 0, 0});
    checkVec(v.grid().originMm, {1, 2, 3});
    CHECK(v.grid().hasPatientSpace);
  }
  SECTION("space dimension (no named space) keeps the grid out of patient space") {
    Volume v =
        write("space dimension: 3\nspace directions: (2,0,0) (0,2,0) (0,0,2)\nspace origin: (5,5,5)\n");
    checkVec(v.grid().spacingMm, {2, 2, 2});
    checkVec(v.grid().originMm, {5, 5, 5});
    CHECK_FALSE(v.grid().hasPatientSpace);
  }
  SECTION("2D image is a volume with one slice") {
    Volume v = write("spacings: 0.5 0.25\n", "dimension: 2\nsizes: 6 4\n");
    CHECK(v.grid().dims == std::array<std::int64_t, 3>{6, 4, 1});
    checkVec(v.grid().spacingMm, {0.5, 0.25, 1});
    CHECK(v.value(5, 3, 0) == 230);
  }
  SECTION("4D with a non-spatial axis of size 1") {
    Volume v = write("space: left-posterior-superior\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n",
                     "dimension: 4\nsizes: 1 4 3 2\n");
    CHECK(v.grid().dims == std::array<std::int64_t, 3>{4, 3, 2});
  }
}

TEST_CASE("NRRD foreign element types are converted", "[engine][io]") {
  TempDir dir;
  auto load = [&](const std::string& type, const std::string& payload, const std::string& endian = "little") {
    writeFile(dir / "t.nrrd", "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: 2 2 1\nendian: " + endian +
                                  "\nencoding: raw\n\n" + payload);
    return loadNrrd(dir / "t.nrrd");
  };
  Volume i8 = load("signed char", bytesOf(std::vector<std::int8_t>{-128, -1, 0, 127}));
  REQUIRE(i8.type() == VoxelType::I16);
  CHECK(std::vector<std::int16_t>(i8.voxels<std::int16_t>().begin(), i8.voxels<std::int16_t>().end()) ==
        std::vector<std::int16_t>{-128, -1, 0, 127});
  Volume i32 = load("int", bytesOf(std::vector<std::int32_t>{-100000, 0, 7, 1 << 24}, true), "big");
  REQUIRE(i32.type() == VoxelType::F32);
  CHECK(i32.value(0, 0, 0) == -100000);
  CHECK(i32.value(1, 1, 0) == 16777216);
  CHECK(load("uint32", bytesOf(std::vector<std::uint32_t>{0, 1, 2, 4000000000u})).value(1, 1, 0) ==
        Approx(4e9));
  CHECK(load("double", bytesOf(std::vector<double>{0.5, -2.25, 3, 4})).value(1, 0, 0) == -2.25);
  CHECK(load("long long", bytesOf(std::vector<std::int64_t>{-5, 0, 5, 1})).value(0, 0, 0) == -5);
  CHECK(load("unsigned short", bytesOf(std::vector<std::uint16_t>{1, 2, 3, 65535})).type() == VoxelType::U16);
}

TEST_CASE("malformed NRRD is rejected naming the file and the field", "[engine][io]") {
  TempDir dir;
  fs::path path = dir / "bad.nrrd";
  auto reject = [&](const std::string& file, const std::string& field, const LoadOptions& options = {}) {
    writeFile(path, file);
    std::string what = errorOf([&] { loadNrrd(path, options); });
    CHECK_THAT(what, Contains(path.string()) && Contains("field '" + field + "'"));
    return what;
  };
  std::string good = bytesOf(kI16);
  reject(nrrdI16("encoding: raw\n") + "\n" + good.substr(0, 20), "sizes");
  reject(nrrdI16("encoding: gzip\n") + "\n" + gzipOf(good).substr(0, 12), "sizes");
  CHECK_THAT(
      reject(
          "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4294967296 4294967296 4294967296\nencoding: raw\n\nx",
          "sizes"),
      Contains("overflows"));
  LoadOptions small;
  small.maxBytes = 1000;
  reject("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10 10 11\nencoding: raw\n\n" + std::string(1100, 'x'),
         "sizes", small);
  // 2^40 voxels claimed by a few bytes of gzip: refused before allocating even without a byte limit.
  LoadOptions unlimited;
  unlimited.maxBytes = std::numeric_limits<std::uint64_t>::max();
  CHECK_THAT(reject("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1048576 1048576 1\nencoding: gzip\n\n" +
                        gzipOf(std::string(4096, '\0')),
                    "sizes", unlimited),
             Contains("cannot inflate"));
  reject("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1048576 1048576 1\nencoding: gzip\n\n" + gzipOf("x"),
         "sizes");
  writeFile(dir / "short.raw", good);
  reject(nrrdI16("encoding: raw\nbyte skip: 100000\ndata file: short.raw\n"), "byte skip");
  reject(nrrdI16("encoding: gzip\nbyte skip: -1\ndata file: short.raw\n"), "byte skip");
  reject(nrrdI16("encoding: raw\nline skip: 9\ndata file: short.raw\n"), "line skip");
  reject("NRRD0004\ntype: complex\ndimension: 3\nsizes: 3 2 2\nencoding: raw\n\n" + good, "type");
  reject(nrrdI16("encoding: zstd\n") + "\n" + good, "encoding");
  CHECK_THAT(reject(nrrdI16("encoding: bzip2\n") + "\n" + good, "encoding"), Contains("bzip2"));
  for (const char* spacing : {"1 0 1", "1 -2 1", "1 1 nan", "1 1 inf", "1 1"})
    reject(nrrdI16(std::string("encoding: raw\nspacings: ") + spacing + "\n") + "\n" + good, "spacings");
  reject("NRRD0004\ntype: short\ndimension: 3\nendian: little\nencoding: raw\n\n" + good, "sizes");
  reject("NRRD0004\ntype: short\ndimension: 3\nsizes: 3 x 2\nendian: little\nencoding: raw\n\n" + good,
         "sizes");
  reject("NRRD0004\ntype: short\ndimension: 3\nsizes: 3 0 2\nendian: little\nencoding: raw\n\n" + good,
         "sizes");
  CHECK_THAT(reject(nrrdI16("encoding: raw\ndata file: nowhere.raw\n"), "data file"),
             Contains("nowhere.raw"));
  reject(nrrdI16("encoding: raw\n") + "data file: LIST\nslice0.raw\n", "data file");
  reject(nrrdI16("encoding: raw\ndata file: s%03d.raw 0 1 1\n"), "data file");
  reject(nrrdI16("encoding: raw\n"), "data file");
  reject("NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nencoding: raw\n\n" + good, "endian");
  reject("NRRD0004\ntype: uchar\ndimension: 4\nsizes: 2 3 2 2\nencoding: raw\n\n" + good, "sizes");
  reject(nrrdI16("space: RAS\nspace directions: (1,0,0) (0,0,0) (0,0,1)\nencoding: raw\n") + "\n" + good,
         "space directions");
  reject(nrrdI16("space directions: (1,0,0) (0,1,0) (0,0,1)\nencoding: raw\n") + "\n" + good,
         "space directions");
  reject(nrrdI16("encoding: raw\nbyte skip: lots\n") + "\n" + good, "byte skip");
  reject("P5 NRRD\n3 2\n", "magic");
  reject("NRRD0009\n", "magic");
  CHECK_THAT(errorOf([&] { loadNrrd(dir / "missing.nrrd"); }), Contains("missing.nrrd"));
}

TEST_CASE("MetaImage .mha and .mhd", "[engine][io]") {
  TempDir dir;
  const std::string dims = "ObjectType = Image\nNDims = 3\nDimSize = 3 2 2\n";
  SECTION(".mha with LOCAL data, offset and transform") {
    writeFile(dir / "a.mha",
              dims +
                  "ElementSpacing = 0.5 0.75 2\nOffset = 1 2 3\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\n"
                  "ElementType = MET_SHORT\nElementByteOrderMSB = False\nElementDataFile = LOCAL\n" +
                  bytesOf(kI16));
    Volume v = loadVolume(dir / "a.mha");
    checkI16(v);
    checkVec(v.grid().spacingMm, {0.5, 0.75, 2});
    checkVec(v.grid().originMm, {1, 2, 3});
    checkVec(v.grid().direction.column(0), {0, 1, 0});
    checkVec(v.grid().direction.column(1), {-1, 0, 0});
    CHECK(v.grid().hasPatientSpace);
  }
  SECTION(".mha big-endian, and zlib-compressed") {
    writeFile(dir / "b.mha",
              dims + "ElementType = MET_SHORT\nBinaryDataByteOrderMSB = True\nElementDataFile = LOCAL\n" +
                  bytesOf(kI16, true));
    checkI16(loadMetaImage(dir / "b.mha"));
    std::string z = zlibOf(bytesOf(kI16, true));
    writeFile(dir / "c.mha",
              dims +
                  "ElementType = MET_SHORT\nElementByteOrderMSB = True\nCompressedData = True\n"
                  "CompressedDataSize = " +
                  std::to_string(z.size()) + "\nElementDataFile = LOCAL\n" + z);
    checkI16(loadMetaImage(dir / "c.mha"));
  }
  SECTION(".mhd with a relative data file, HeaderSize, compression, foreign types") {
    writeFile(dir / "d.raw", "HEAD" + bytesOf(kI16));
    writeFile(
        dir / "d.mhd",
        dims + "ElementSize = 2 2 2\nElementType = MET_SHORT\nHeaderSize = 4\nElementDataFile = d.raw\n");
    Volume v = loadVolume(dir / "d.mhd");
    checkI16(v);
    checkVec(v.grid().spacingMm, {2, 2, 2});
    CHECK_FALSE(v.grid().hasPatientSpace);
    writeFile(dir / "e.mhd", dims + "ElementType = MET_SHORT\nHeaderSize = -1\nElementDataFile = d.raw\n");
    checkI16(loadMetaImage(dir / "e.mhd"));
    writeFile(dir / "f.zraw", zlibOf(bytesOf(kI16, true)));
    writeFile(dir / "f.mhd",
              dims +
                  "ElementType = MET_SHORT\nElementByteOrderMSB = True\nCompressedData = True\n"
                  "ElementDataFile = f.zraw\n");
    checkI16(loadMetaImage(dir / "f.mhd"));
    writeFile(dir / "g.raw", bytesOf(std::vector<double>{1.5, -2, 3, 4}));
    writeFile(dir / "g.mhd", "NDims = 2\nDimSize = 2 2\nElementType = MET_DOUBLE\nElementDataFile = g.raw\n");
    Volume g = loadMetaImage(dir / "g.mhd");
    CHECK(g.type() == VoxelType::F32);
    CHECK(g.grid().dims == std::array<std::int64_t, 3>{2, 2, 1});
    CHECK(g.value(1, 0, 0) == -2);
  }
  SECTION("malformed MetaImage") {
    fs::path path = dir / "bad.mhd";
    writeFile(dir / "small.raw", bytesOf(kI16));
    auto reject = [&](const std::string& header, const std::string& field) {
      writeFile(path, header);
      CHECK_THAT(errorOf([&] { loadMetaImage(path); }),
                 Contains(path.string()) && Contains("field '" + field + "'"));
    };
    const std::string tail = "ElementDataFile = small.raw\n";
    reject(dims + "ElementType = MET_SHORT\nHeaderSize = 99999\n" + tail, "HeaderSize");
    reject("NDims = 3\nDimSize = 3 2 4\nElementType = MET_SHORT\n" + tail, "DimSize");
    reject("NDims = 3\nDimSize = 3 2\nElementType = MET_SHORT\n" + tail, "DimSize");
    reject(dims + "ElementType = MET_COMPLEX\n" + tail, "ElementType");
    reject(dims + "ElementType = MET_SHORT\nElementNumberOfChannels = 3\n" + tail, "ElementNumberOfChannels");
    reject(dims + "ElementSpacing = 1 0 1\nElementType = MET_SHORT\n" + tail, "ElementSpacing");
    reject(dims + "ElementType = MET_SHORT\nElementDataFile = LIST\n", "ElementDataFile");
    reject(dims + "ElementType = MET_SHORT\nElementDataFile = gone.raw\n", "ElementDataFile");
    reject(dims + "ElementType = MET_SHORT\n", "ElementDataFile");
    reject(dims + "ElementType = MET_SHORT\nCompressedData = True\nCompressedDataSize = 99999\n" + tail,
           "CompressedDataSize");
    reject("NDims = 4\nDimSize = 3 2 2 1\nElementType = MET_SHORT\n" + tail, "NDims");
  }
}

TEST_CASE("raw files with explicit options", "[engine][io]") {
  TempDir dir;
  writeFile(dir / "v.bin", std::string(16, '\x7f') + bytesOf(kI16, true) + "trailing bytes are fine");
  RawOptions raw;
  raw.dims = {3, 2, 2};
  raw.type = VoxelType::I16;
  raw.spacingMm = {0.5, 0.5, 1};
  raw.originMm = {1, 2, 3};
  raw.bigEndian = true;
  raw.headerBytes = 16;
  Volume v = loadRaw(dir / "v.bin", raw);
  checkI16(v);
  CHECK(v.grid().originMm == Vec3{1, 2, 3});
  CHECK(v.name == (dir / "v.bin").string());
  raw.headerBytes = 1 << 20;
  CHECK_THAT(errorOf([&] { loadRaw(dir / "v.bin", raw); }), Contains("headerBytes"));
  raw.headerBytes = 16;
  raw.dims = {30, 20, 20};
  CHECK_THAT(errorOf([&] { loadRaw(dir / "v.bin", raw); }), Contains("v.bin") && Contains("field 'dims'"));
  raw.dims = {3, 2, 2};
  raw.spacingMm = {1, std::nan(""), 1};
  CHECK_THAT(errorOf([&] { loadRaw(dir / "v.bin", raw); }), Contains("spacingMm"));
  CHECK_THAT(errorOf([&] { loadVolume(dir / "v.bin"); }), Contains("raw options"));
}

TEST_CASE("image stacks: multi-page TIFF and a directory of PNG slices", "[engine][io]") {
  TempDir dir;
  const int w = 5, h = 4, pages = 3;
  auto pixel = [](int x, int y, int z) { return std::uint16_t(1000 * z + 10 * y + x); };
  {
    auto out = OIIO::ImageOutput::create("tiff");
    REQUIRE(out);
    std::vector<OIIO::ImageSpec> specs(pages, OIIO::ImageSpec(w, h, 1, OIIO::TypeDesc::UINT16));
    REQUIRE(out->open((dir / "stack.tif").string(), pages, specs.data()));
    for (int z = 0; z < pages; ++z) {
      if (z > 0)
        REQUIRE(out->open((dir / "stack.tif").string(), specs[z], OIIO::ImageOutput::AppendSubimage));
      std::vector<std::uint16_t> px;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) px.push_back(pixel(x, y, z));
      REQUIRE(out->write_image(OIIO::TypeDesc::UINT16, px.data()));
    }
    out->close();
  }
  Volume tif = loadVolume(dir / "stack.tif");
  REQUIRE(tif.type() == VoxelType::U16);
  REQUIRE(tif.grid().dims == std::array<std::int64_t, 3>{w, h, pages});
  CHECK(tif.value(0, 0, 0) == 0);  // row 0 of the image is j = 0
  CHECK(tif.value(4, 3, 2) == pixel(4, 3, 2));
  CHECK(tif.value(1, 2, 1) == pixel(1, 2, 1));

  fs::create_directories(dir / "png");
  auto writePng = [&](const std::string& name, int value, int width) {
    auto out = OIIO::ImageOutput::create("png");
    REQUIRE(out);
    std::vector<std::uint8_t> px(std::size_t(width * h), std::uint8_t(value));
    REQUIRE(out->open((dir / "png" / name).string(), OIIO::ImageSpec(width, h, 1, OIIO::TypeDesc::UINT8)));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  };
  writePng("slice10.png", 30, w);
  writePng("slice2.png", 20, w);
  writePng("slice1.png", 10, w);
  writeFile(dir / "png" / "notes.txt", "not an image");
  Volume png = loadVolume(dir / "png");
  REQUIRE(png.type() == VoxelType::U8);
  REQUIRE(png.grid().dims == std::array<std::int64_t, 3>{w, h, 3});
  CHECK(png.value(0, 0, 0) == 10);  // natural order
  CHECK(png.metadata.notes.empty());
  CHECK(png.value(2, 1, 1) == 20);
  CHECK(png.value(4, 3, 2) == 30);
  CHECK(png.name == (dir / "png").string());

  writePng("slice3.png", 40, w + 1);
  CHECK_THAT(errorOf([&] { loadVolume(dir / "png"); }), Contains("slice3.png") && Contains("same size"));
  CHECK_THAT(errorOf([&] { loadImageStack({}); }), Contains("no image files"));
}

TEST_CASE("colour slices load as their luminance, with a note, never as one channel", "[engine][io][stack]") {
  // Finding 8 of issue 12: a folder of RGB PNGs used to load its red channel alone, silently.
  TempDir dir;
  const int w = 3, h = 2;
  auto writeSlice = [&](const std::string& name, int channels, std::vector<std::uint8_t> rgba) {
    auto out = OIIO::ImageOutput::create("png");
    REQUIRE(out);
    std::vector<std::uint8_t> px;
    for (int i = 0; i < w * h; ++i) px.insert(px.end(), rgba.begin(), rgba.begin() + channels);
    REQUIRE(out->open((dir / name).string(), OIIO::ImageSpec(w, h, channels, OIIO::TypeDesc::UINT8)));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  };
  fs::create_directories(dir / "rgb");
  writeSlice("rgb/a.png", 3, {200, 100, 50, 0});
  writeSlice("rgb/b.png", 3, {0, 0, 255, 0});
  Volume rgb = loadVolume(dir / "rgb");
  CHECK(rgb.value(1, 1, 0) == std::round(0.2126 * 200 + 0.7152 * 100 + 0.0722 * 50));  // 118, not 200
  CHECK(rgb.value(2, 0, 1) == std::round(0.0722 * 255));
  REQUIRE(rgb.metadata.notes.size() == 1);
  CHECK_THAT(rgb.metadata.notes[0], Contains("luminance"));
  // RGBA: the alpha is no part of the value.
  fs::create_directories(dir / "rgba");
  writeSlice("rgba/a.png", 4, {10, 10, 10, 0});
  Volume rgba = loadVolume(dir / "rgba");
  CHECK(rgba.value(0, 0, 0) == 10);
  CHECK_THAT(rgba.metadata.notes.at(0), Contains("luminance") && Contains("ignored"));
  // Slices that disagree in their channels are refused, naming the file.
  fs::create_directories(dir / "mixed");
  writeSlice("mixed/a.png", 1, {7, 0, 0, 0});
  writeSlice("mixed/b.png", 3, {7, 7, 7, 0});
  CHECK_THAT(errorOf([&] { loadVolume(dir / "mixed"); }), Contains("b.png") && Contains("channels"));
}

TEST_CASE("progress is reported up to completion", "[engine][io]") {
  TempDir dir;
  Grid grid;
  grid.dims = {64, 64, 64};
  saveNrrd(patterned(VoxelType::F32, grid), dir / "p.nrrd", {NrrdEncoding::Gzip, false});
  LoadOptions options;
  std::vector<double> seen;
  options.progress = [&](double f) { seen.push_back(f); };
  loadVolume(dir / "p.nrrd", options);
  REQUIRE_FALSE(seen.empty());
  CHECK(seen.back() == 1.0);
  CHECK(std::is_sorted(seen.begin(), seen.end()));
}

TEST_CASE("shared data sets load with the documented geometry", "[engine][io][data]") {
  fs::path root = TILECAST_SHARED_DATA;
  if (!fs::is_directory(root)) {
    WARN("skipped: no shared data folder at " << root);
    return;
  }
  struct Expected {
    const char* file;
    VoxelType type;
    std::array<std::int64_t, 3> dims;
    Vec3 spacing;
    double lo, hi;  // NaN: not checked
  };
  const double any = std::nan("");
  const Expected sets[] = {
      {"ct-head/CThead_256x256x113_int16_BE.raw.nhdr", VoxelType::I16, {256, 256, 113}, {1, 1, 2}, 0, 3272},
      {"hn-ct-dose/ct_128x128x128_int16.raw.nhdr",
       VoxelType::I16,
       {128, 128, 128},
       {3.906, 3.906, 2.5},
       any,
       any},
      {"hn-ct-dose/dose_Gy_128x128x128_float32.raw.nhdr",
       VoxelType::F32,
       {128, 128, 128},
       {3.906, 3.906, 2.5},
       0,
       72.7},
      {"headsq/headsq.raw.nhdr", VoxelType::I16, {64, 64, 93}, {3.2, 3.2, 1.5}, 0, 3926},
      {"engine/engine_256x256x128_uint8.nhdr", VoxelType::U8, {256, 256, 128}, {1, 1, 1}, any, any},
  };
  for (const Expected& e : sets) {
    fs::path path = root / e.file;
    if (!fs::exists(path)) {
      WARN("skipped: " << path << " is absent");
      continue;
    }
    INFO(path);
    Volume v = loadVolume(path);
    CHECK(v.type() == e.type);
    CHECK(v.grid().dims == e.dims);
    checkVec(v.grid().spacingMm, e.spacing);
    if (!std::isnan(e.lo)) CHECK(v.range().lo == Approx(e.lo).margin(0.05));
    if (!std::isnan(e.hi)) CHECK(v.range().hi == Approx(e.hi).margin(0.05));
    CHECK(v.range().hi > v.range().lo);
  }
}

TEST_CASE("a PNG chunk that declares more bytes than the file holds is refused before anything is allocated",
          "[engine][io][stack]") {
  // The fuzz finding: a 251-byte PNG whose tEXt chunk declared 1.7 GB, which libpng allocated.
  TempDir dir;
  fs::create_directories(dir / "png");
  {
    auto out = OIIO::ImageOutput::create("png");
    REQUIRE(out);
    std::vector<std::uint8_t> px(4 * 4, 7);
    REQUIRE(out->open((dir / "png/a.png").string(), OIIO::ImageSpec(4, 4, 1, OIIO::TypeDesc::UINT8)));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  CHECK(loadVolume(dir / "png").value(1, 1, 0) == 7);  // the file as written loads
  std::string bytes;
  {
    std::ifstream in(dir / "png/a.png", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  REQUIRE(bytes.size() > 33);
  // After the signature (8) and IHDR (12 + 13): a tEXt chunk declaring 1.7 GB, then the rest.
  const std::string text = std::string("\x65\xff\xff\x00", 4) + "tEXt" + "Comment";
  bytes.insert(33, text);
  {
    std::ofstream out(dir / "png/a.png", std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  CHECK_THROWS_WITH(loadVolume(dir / "png"), Contains("a.png") && Contains("tEXt chunk") && Contains("declares 1711275776"));
}
