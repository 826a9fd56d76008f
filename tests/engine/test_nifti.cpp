// NIfTI-1/2 files written by the test with the nifti2 library: sform and qform placement turned
// into LPS, scaling, types, compression, and malformed files.
#include <nifti2_io.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "dicom_test_util.hpp"
#include "tilecast/volume_io.hpp"
#include "../error_text.hpp"

namespace fs = std::filesystem;
using namespace tilecast;
using Catch::Matchers::Contains;
using dicomtest::TempDir;

using tilecast::test::errorOf;

namespace {
// A 4 × 3 × 2 volume whose voxel (i, j, k) holds i + 10 j + 100 k, in the given type.
struct NiftiSpec {
  int datatype = DT_INT16;
  int sformCode = 0, qformCode = 0;
  double srow[3][4] = {{2, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 4, 0}};
  double quaternion[3] = {0, 0, 0}, qoffset[3] = {0, 0, 0};
  double pixdim[3] = {1, 1, 1};
  double slope = 0, intercept = 0;
  int niftiType = NIFTI_FTYPE_NIFTI1_1;
  std::int64_t nt = 1;

  void write(const fs::path& file) const {
    std::int64_t dims[8] = {nt > 1 ? 4 : 3, 4, 3, 2, nt, 1, 1, 1};
    nifti_image* nim = nifti_make_new_nim(dims, datatype, 1);
    REQUIRE(nim);
    for (std::int64_t n = 0; n < nim->nvox; ++n) {
      double v = double(n % 4 + 10 * ((n / 4) % 3) + 100 * ((n / 12) % 2));
      char* p = static_cast<char*>(nim->data) + n * nim->nbyper;
      if (datatype == DT_INT16) { auto x = std::int16_t(v); std::memcpy(p, &x, 2); }
      if (datatype == DT_UINT8) { auto x = std::uint8_t(v); std::memcpy(p, &x, 1); }
      if (datatype == DT_UINT16) { auto x = std::uint16_t(v); std::memcpy(p, &x, 2); }
      if (datatype == DT_FLOAT32) { auto x = float(v); std::memcpy(p, &x, 4); }
      if (datatype == DT_FLOAT64) std::memcpy(p, &v, 8);
    }
    nim->sform_code = sformCode;
    nim->qform_code = qformCode;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = srow[r][c];
    nim->quatern_b = quaternion[0], nim->quatern_c = quaternion[1], nim->quatern_d = quaternion[2];
    nim->qoffset_x = qoffset[0], nim->qoffset_y = qoffset[1], nim->qoffset_z = qoffset[2];
    nim->qfac = 1;
    nim->dx = nim->pixdim[1] = pixdim[0];
    nim->dy = nim->pixdim[2] = pixdim[1];
    nim->dz = nim->pixdim[3] = pixdim[2];
    nim->scl_slope = slope, nim->scl_inter = intercept;
    nim->xyz_units = NIFTI_UNITS_MM;
    nim->nifti_type = niftiType;
    REQUIRE(nifti_set_filenames(nim, file.string().c_str(), 0, 1) == 0);
    nifti_image_write(nim);
    nifti_image_free(nim);
    REQUIRE(fs::exists(file));
  }
};

void checkColumn(const Grid& g, int j, Vec3 expected) {
  Vec3 c = g.direction.column(j);
  for (int a = 0; a < 3; ++a) CHECK(c[a] == Approx(expected[a]).margin(1e-6));
}

}  // namespace

TEST_CASE("a NIfTI sform places the grid, turned from RAS into LPS", "[io][nifti]") {
  TempDir dir;
  NiftiSpec spec;
  spec.sformCode = NIFTI_XFORM_SCANNER_ANAT;
  // i along +y (RAS, anterior) 2 mm, j along -x (right) 3 mm, k along +z 4 mm; origin (10, 20, 30).
  double srow[3][4] = {{0, -3, 0, 10}, {2, 0, 0, 20}, {0, 0, 4, 30}};
  std::memcpy(spec.srow, srow, sizeof srow);
  // A qform that disagrees: the sform wins when its code is positive.
  spec.qformCode = NIFTI_XFORM_SCANNER_ANAT;
  spec.qoffset[0] = 99;
  spec.write(dir / "s.nii");
  Volume v = loadVolume(dir / "s.nii");
  const Grid& g = v.grid();
  CHECK(g.dims == std::array<std::int64_t, 3>{4, 3, 2});
  CHECK(g.hasPatientSpace);
  CHECK(g.spacingMm.x == Approx(2));
  CHECK(g.spacingMm.y == Approx(3));
  CHECK(g.spacingMm.z == Approx(4));
  // LPS = (-x, -y, z) of RAS: +y (anterior) becomes -y, -x (right) becomes +x (left).
  checkColumn(g, 0, {0, -1, 0});
  checkColumn(g, 1, {1, 0, 0});
  checkColumn(g, 2, {0, 0, 1});
  CHECK(g.originMm.x == Approx(-10));
  CHECK(g.originMm.y == Approx(-20));
  CHECK(g.originMm.z == Approx(30));
  CHECK(v.type() == VoxelType::I16);
  CHECK(v.value(3, 2, 1) == 123);
}

TEST_CASE("a NIfTI qform places the grid when there is no sform", "[io][nifti]") {
  TempDir dir;
  NiftiSpec spec;
  spec.qformCode = NIFTI_XFORM_SCANNER_ANAT;
  // 90° about z: quaternion (b, c, d) = (0, 0, sin 45°); R maps i to +y, j to -x (RAS).
  spec.quaternion[2] = std::sqrt(0.5);
  spec.pixdim[0] = 2, spec.pixdim[1] = 3, spec.pixdim[2] = 4;
  spec.qoffset[0] = 10, spec.qoffset[1] = 20, spec.qoffset[2] = 30;
  spec.write(dir / "q.nii.gz");  // compressed on the way
  Volume v = loadVolume(dir / "q.nii.gz");
  const Grid& g = v.grid();
  CHECK(g.spacingMm.x == Approx(2));
  CHECK(g.spacingMm.z == Approx(4));
  checkColumn(g, 0, {0, -1, 0});
  checkColumn(g, 1, {1, 0, 0});
  CHECK(g.originMm.x == Approx(-10));
  CHECK(g.originMm.z == Approx(30));
  CHECK(v.value(1, 1, 1) == 111);
}

TEST_CASE("NIfTI without sform or qform is a plain voxel grid", "[io][nifti]") {
  TempDir dir;
  NiftiSpec spec;
  spec.pixdim[0] = 0.5, spec.pixdim[1] = 0.5, spec.pixdim[2] = 2;
  spec.datatype = DT_UINT8;
  spec.niftiType = NIFTI_FTYPE_NIFTI2_1;  // and in NIfTI-2
  spec.write(dir / "plain.nii");
  Volume v = loadVolume(dir / "plain.nii");
  CHECK_FALSE(v.grid().hasPatientSpace);
  CHECK(v.grid().spacingMm.z == Approx(2));
  CHECK(v.type() == VoxelType::U8);
  CHECK(v.value(2, 1, 0) == 12);
}

TEST_CASE("NIfTI scl_slope and scl_inter are applied, to i16 when integral, else f32", "[io][nifti]") {
  TempDir dir;
  NiftiSpec spec;
  spec.slope = 1, spec.intercept = -1024;
  spec.write(dir / "hu.nii");
  Volume hu = loadVolume(dir / "hu.nii");
  CHECK(hu.type() == VoxelType::I16);
  CHECK(hu.value(1, 0, 1) == 101 - 1024);
  spec.slope = 0.5, spec.intercept = 1;
  spec.datatype = DT_UINT16;
  spec.write(dir / "half.nii.gz");
  Volume half = loadVolume(dir / "half.nii.gz");
  CHECK(half.type() == VoxelType::F32);
  CHECK(half.value(1, 0, 1) == Approx(0.5 * 101 + 1));
  spec = NiftiSpec{};
  spec.datatype = DT_FLOAT64;  // converted as the other loaders convert doubles
  spec.write(dir / "d.nii");
  Volume d = loadVolume(dir / "d.nii");
  CHECK(d.type() == VoxelType::F32);
  CHECK(d.value(3, 2, 1) == 123);
}

TEST_CASE("truncated, 4D and oversized NIfTI files are refused before the data is read", "[io][nifti]") {
  TempDir dir;
  NiftiSpec spec;
  spec.write(dir / "cut.nii");
  fs::resize_file(dir / "cut.nii", fs::file_size(dir / "cut.nii") - 20);
  CHECK_THAT(errorOf([&] { loadVolume(dir / "cut.nii"); }), Contains("cut.nii") && Contains("vox_offset"));
  spec.nt = 3;
  spec.write(dir / "4d.nii");
  CHECK_THAT(errorOf([&] { loadVolume(dir / "4d.nii"); }), Contains("4d.nii") && Contains("3 volumes"));
  spec.nt = 1;
  spec.write(dir / "ok.nii");
  LoadOptions options;
  options.maxBytes = 40;  // 24 voxels of i16
  CHECK_THAT(errorOf([&] { loadVolume(dir / "ok.nii", options); }), Contains("limit of 40"));
  std::ofstream(dir / "junk.nii") << "not a nifti file at all";
  CHECK_THAT(errorOf([&] { loadVolume(dir / "junk.nii"); }), Contains("junk.nii"));
}
