// RTDOSE: the four encodings of the shared test dose, a 16-bit dose the test writes itself, frame
// offsets (relative, absolute, descending) and inconsistent frame counts.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "dicom_test_util.hpp"
#include "io/dicom_image.hpp"
#include "tilecast/volume_io.hpp"
#include "../error_text.hpp"

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;
using dicomtest::TempDir;

using tilecast::test::errorOf;

namespace {
// A 16-bit RTDOSE of frames × 3 × 2, stored value of voxel (i, j, f) = 100 f + 10 j + i.
struct Dose16 {
  int frames = 4;
  std::string offsets = "0\\2.5\\5\\7.5";
  std::string numberOfFrames = "4";
  tilecast::Vec3 positionMm{-20, 10, 30};
  double scaling = 0.001;

  void write(const fs::path& file) const {
    dicomtest::Object o;
    o.text(0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.481.2");
    o.text(0x0008, 0x0018, gdcm::VR::UI, "1.2.3.100.1");
    o.text(0x0008, 0x0060, gdcm::VR::CS, "RTDOSE");
    o.text(0x0020, 0x000E, gdcm::VR::UI, "1.2.3.100");
    o.text(0x0020, 0x0032, gdcm::VR::DS, dicomtest::ds(positionMm));
    o.text(0x0020, 0x0037, gdcm::VR::DS, "1\\0\\0\\0\\1\\0");
    o.text(0x0020, 0x0052, gdcm::VR::UI, "1.2.3.9");
    o.us(0x0028, 0x0002, 1);
    o.text(0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    o.text(0x0028, 0x0008, gdcm::VR::IS, numberOfFrames);
    o.us(0x0028, 0x0010, 2);
    o.us(0x0028, 0x0011, 3);
    o.text(0x0028, 0x0030, gdcm::VR::DS, "4\\3");
    o.us(0x0028, 0x0100, 16);
    o.us(0x0028, 0x0101, 16);
    o.us(0x0028, 0x0102, 15);
    o.us(0x0028, 0x0103, 0);
    o.text(0x3004, 0x0002, gdcm::VR::CS, "GY");
    o.text(0x3004, 0x0004, gdcm::VR::CS, "PHYSICAL");
    o.text(0x3004, 0x000C, gdcm::VR::DS, offsets);
    o.text(0x3004, 0x000E, gdcm::VR::DS, std::to_string(scaling));
    std::vector<std::uint16_t> v;
    for (int f = 0; f < frames; ++f)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i) v.push_back(std::uint16_t(100 * f + 10 * j + i));
    o.pixels(v.data(), v.size() * 2);
    o.write(file);
  }
};

}  // namespace

TEST_CASE("the shared RTDOSE in four encodings loads to the same dose on the documented grid",
          "[io][dicom][rtdose][data]") {
  fs::path dir = fs::path(TILECAST_SHARED_DATA) / "dicom-rt";
  if (!fs::is_directory(dir)) {
    WARN("skipped: " << dir << " not found");
    return;
  }
  // SOURCE.txt and gdcmdump: 15 frames of 10 × 10, PixelSpacing 10\10, GridFrameOffsetVector
  // 0..70 step 5, IPP (189.43125, 199.43125, -761.87), DoseGridScaling 1e-6, 32-bit stored
  // 795000..1254000, so 0.795..1.254 (RELATIVE).
  Volume le = loadVolume(dir / "rtdose.dcm");
  const Grid& g = le.grid();
  CHECK(g.dims == std::array<std::int64_t, 3>{10, 10, 15});
  CHECK(g.spacingMm.x == Approx(10));
  CHECK(g.spacingMm.y == Approx(10));
  CHECK(g.spacingMm.z == Approx(5));
  CHECK(g.originMm.x == Approx(189.43125));
  CHECK(g.originMm.y == Approx(199.43125));
  CHECK(g.originMm.z == Approx(-761.87));
  CHECK(g.worldFromVoxel({0, 0, 14}).z == Approx(-761.87 + 70));
  CHECK(le.type() == VoxelType::F32);
  CHECK(le.range().lo == Approx(0.795));
  CHECK(le.range().hi == Approx(1.254));
  CHECK(le.metadata.modality == "RTDOSE");
  CHECK(le.metadata.units == "RELATIVE");
  CHECK(le.metadata.frameOfReferenceUid == "2.22.222.2.222222.2.2222222222222222222222222222.2");
  // The first stored value, e8 0e 13 00 little-endian, is 1249000.
  CHECK(le.value(0, 0, 0) == Approx(1.249));
  for (const char* name : {"rtdose_expb.dcm", "rtdose_rle.dcm"}) {
    INFO(name);
    Volume other = loadVolume(dir / name);
    REQUIRE(other.grid().dims == g.dims);
    CHECK(std::equal(other.bytes().begin(), other.bytes().end(), le.bytes().begin()));
  }
  // One frame of pixel data against 15 offsets: read as that one frame, and said so.
  Volume one = loadVolume(dir / "rtdose_1frame.dcm");
  REQUIRE(one.grid().dims == std::array<std::int64_t, 3>{10, 10, 1});
  CHECK(std::equal(one.bytes().begin(), one.bytes().end(), le.bytes().begin()));
  REQUIRE_FALSE(one.metadata.notes.empty());
  CHECK_THAT(one.metadata.notes[0], Contains("1 frame") && Contains("15 offsets"));
}

TEST_CASE("a 16-bit RTDOSE is scaled by DoseGridScaling into Gy on its frame offsets", "[io][dicom][rtdose]") {
  TempDir dir;
  Dose16 dose;
  dose.write(dir / "dose.dcm");
  Volume v = loadVolume(dir / "dose.dcm");
  REQUIRE(v.grid().dims == std::array<std::int64_t, 3>{3, 2, 4});
  CHECK(v.grid().spacingMm.x == Approx(3));  // PixelSpacing 4\3: columns 3 mm apart
  CHECK(v.grid().spacingMm.y == Approx(4));
  CHECK(v.grid().spacingMm.z == Approx(2.5));
  CHECK(v.metadata.units == "Gy");
  for (int f = 0; f < 4; ++f) CHECK(v.value(2, 1, f) == Approx(0.001 * (100 * f + 12)));

  SECTION("descending offsets put the frames in ascending order") {
    dose.offsets = "0\\-2.5\\-5\\-7.5";
    dose.write(dir / "down.dcm");
    Volume d = loadVolume(dir / "down.dcm");
    CHECK(d.grid().originMm.z == Approx(30 - 7.5));
    CHECK(d.value(0, 0, 0) == Approx(0.3));  // frame 3 is the lowest
  }
  SECTION("absolute offsets start at ImagePositionPatient's z") {
    dose.offsets = "30\\32.5\\35\\37.5";
    dose.write(dir / "abs.dcm");
    Volume a = loadVolume(dir / "abs.dcm");
    CHECK(a.grid().originMm.z == Approx(30));
    CHECK(a.grid().spacingMm.z == Approx(2.5));
  }
  SECTION("offsets that are neither relative nor absolute are refused") {
    dose.offsets = "12\\14.5\\17\\19.5";
    dose.write(dir / "bad.dcm");
    CHECK_THAT(errorOf([&] { loadVolume(dir / "bad.dcm"); }),
               Contains("bad.dcm") && Contains("GridFrameOffsetVector (3004,000C)"));
  }
}

TEST_CASE("an RTDOSE whose frame count disagrees with its offsets or pixel data is refused",
          "[io][dicom][rtdose]") {
  TempDir dir;
  Dose16 dose;
  dose.offsets = "0\\2.5\\5";  // 3 offsets, 4 frames
  dose.write(dir / "offsets.dcm");
  CHECK_THAT(errorOf([&] { loadVolume(dir / "offsets.dcm"); }),
             Contains("offsets.dcm") && Contains("NumberOfFrames (0028,0008)") && Contains("3 offsets"));
  dose = Dose16{};
  dose.numberOfFrames = "6";
  dose.offsets = "0\\1\\2\\3\\4\\5";  // 6 frames announced, 4 stored
  dose.write(dir / "frames.dcm");
  CHECK_THAT(errorOf([&] { loadVolume(dir / "frames.dcm"); }),
             Contains("frames.dcm") && Contains("PixelData (7FE0,0010)"));
  dose = Dose16{};
  dose.write(dir / "cut.dcm");
  dicomtest::truncateFile(dir / "cut.dcm", fs::file_size(dir / "cut.dcm") - 10);
  CHECK_THAT(errorOf([&] { loadVolume(dir / "cut.dcm"); }), Contains("cut.dcm") && Contains("PixelData"));
}

TEST_CASE("slices are ordered by position, and a position that is not a finite number is refused", "[io][dicom]") {
  auto label = [](std::size_t i) { return "frame " + std::to_string(i); };
  const io::SliceOrder o = io::orderSlices({7.5, -2.5, 2.5, 12.5}, label, "dose.dcm", "GridFrameOffsetVector");
  CHECK(o.order == std::vector<std::size_t>{1, 2, 0, 3});
  CHECK(o.spacingMm == 5.0);
  for (double bad : {double(NAN), double(INFINITY), -double(INFINITY)})
    CHECK_THROWS_WITH(io::orderSlices({0.0, bad, 5.0}, label, "dose.dcm", "GridFrameOffsetVector"),
                      Catch::Contains("dose.dcm") && Catch::Contains("GridFrameOffsetVector") &&
                          Catch::Contains("frame 1") && Catch::Contains("finite"));
  CHECK_THROWS_WITH(io::orderSlices({0.0, 5.0, 5.0}, label, "dose.dcm", "GridFrameOffsetVector"),
                    Catch::Contains("same position"));
}
