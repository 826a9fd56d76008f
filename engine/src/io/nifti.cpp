// NIfTI-1 and NIfTI-2 (.nii, .nii.gz) through nifti2_io: the header is read and checked alone,
// then the data, then the grid is turned from NIfTI's RAS into LPS.
#include <nifti2_io.h>

#include <cmath>
#include <memory>
#include <mutex>

#include "io/rescale.hpp"

namespace tilecast {

namespace {

namespace fs = std::filesystem;

// Axis directions of an sform closer to orthogonal than this are taken as a rotation.
constexpr double kShearTolerance = 1e-4;
constexpr std::uint64_t kMaxInflateRatio = 1032;  // zlib's limit, as for gzip NRRD
constexpr std::uint64_t kInflateSlack = std::uint64_t{64} << 10;

struct NiftiFree {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiFree>;

io::ElementType elementTypeOf(const fs::path& path, int datatype) {
  using E = io::ElementType;
  switch (datatype) {
    case DT_UINT8: return E::U8;
    case DT_INT8: return E::I8;
    case DT_INT16: return E::I16;
    case DT_UINT16: return E::U16;
    case DT_INT32: return E::I32;
    case DT_UINT32: return E::U32;
    case DT_INT64: return E::I64;
    case DT_UINT64: return E::U64;
    case DT_FLOAT32: return E::F32;
    case DT_FLOAT64: return E::F64;
    default: break;
  }
  throw VolumeError(path, "datatype",
                    std::string("'") + nifti_datatype_string(datatype) +
                        "' is not a scalar type (complex, RGB and 128-bit data are not supported)");
}

double& component(Vec3& v, int a) { return a == 0 ? v.x : a == 1 ? v.y : v.z; }

double unitScaleMm(const nifti_image& nim) {
  switch (nim.xyz_units) {
    case NIFTI_UNITS_METER: return 1000.0;
    case NIFTI_UNITS_MICRON: return 0.001;
    default: return 1.0;  // mm, or unknown (taken as mm, as every NIfTI reader does)
  }
}

void checkDims(const fs::path& path, const nifti_image& nim) {
  for (int a = 1; a <= 3; ++a)
    if (nim.dim[a] < 1 && a <= nim.ndim)
      throw VolumeError(path, "dim", "dim[" + std::to_string(a) + "] is " + std::to_string(nim.dim[a]));
  std::int64_t extra = 1;
  for (int a = 4; a <= nim.ndim && a <= 7; ++a) extra *= std::max<std::int64_t>(1, nim.dim[a]);
  if (extra > 1)
    throw VolumeError(path, "dim",
                      std::to_string(nim.ndim) + "-D data holding " + std::to_string(extra) +
                          " volumes; only one 3D volume loads (extract it first)");
}

// An affine (ijk → RAS mm) as a grid in LPS; false when its axes are sheared.
bool gridFromAffine(const nifti_dmat44& m, double unitMm, Grid& grid) {
  Vec3 columns[3];
  for (int j = 0; j < 3; ++j) {
    // RAS → LPS: negate x and y.
    Vec3 c{-m.m[0][j], -m.m[1][j], m.m[2][j]};
    c = c * unitMm;
    double s = length(c);
    if (!(s > 0) || !std::isfinite(s)) return false;
    columns[j] = c / s;
    component(grid.spacingMm, j) = s;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (std::abs(dot(columns[a], columns[b])) > kShearTolerance) return false;
  grid.direction = Mat3::fromColumns(columns[0], columns[1], columns[2]);
  grid.originMm = Vec3{-m.m[0][3], -m.m[1][3], m.m[2][3]} * unitMm;
  grid.hasPatientSpace = true;
  return true;
}

Grid gridOf(const fs::path& path, const nifti_image& nim, std::vector<std::string>& notes) {
  Grid grid;
  grid.dims = {std::max<std::int64_t>(1, nim.nx), std::max<std::int64_t>(1, nim.ny),
               std::max<std::int64_t>(1, nim.nz)};
  double unit = unitScaleMm(nim);
  if (nim.sform_code > 0) {
    if (gridFromAffine(nim.sto_xyz, unit, grid)) return grid;
    if (nim.qform_code <= 0)
      throw VolumeError(path, "srow_x", "the sform shears the voxel axes and there is no qform to fall back on");
    notes.push_back("the sform shears the voxel axes; the qform places the grid instead");
  }
  if (nim.qform_code > 0) {
    if (!gridFromAffine(nim.qto_xyz, unit, grid))
      throw VolumeError(path, "pixdim", "the qform has a zero or non-finite voxel size");
    return grid;
  }
  grid.spacingMm = Vec3{nim.dx, nim.dy, nim.dz} * unit;
  for (int a = 0; a < 3; ++a)
    if (grid.dims[a] == 1 && !(grid.spacingMm[a] > 0)) component(grid.spacingMm, a) = 1;
  notes.push_back("neither sform nor qform is set: a voxel grid without patient space");
  return grid;
}

void checkPayload(const fs::path& path, const nifti_image& nim, std::uint64_t bytes) {
  std::uint64_t size = io::fileSize(path, path, "");
  bool gz = io::toLower(path.extension().string()) == ".gz";
  std::uint64_t offset = nim.iname_offset > 0 ? std::uint64_t(nim.iname_offset) : 0;
  if (!gz && (offset > size || size - offset < bytes))
    throw VolumeError(path, "vox_offset",
                      "the file holds " + std::to_string(offset > size ? 0 : size - offset) +
                          " bytes of data after the header but the header describes " + std::to_string(bytes));
  if (gz && bytes > size * kMaxInflateRatio + kInflateSlack)
    throw VolumeError(path, "dim",
                      std::to_string(size) + " compressed bytes cannot inflate to the " + std::to_string(bytes) +
                          " bytes the header describes");
}

}  // namespace

Volume loadNifti(const std::filesystem::path& path, const LoadOptions& options) {
  static std::once_flag quiet;
  std::call_once(quiet, [] { nifti_set_debug_level(0); });  // errors are reported as VolumeError
  NiftiPtr nim(nifti_image_read(path.string().c_str(), 0));
  if (!nim) throw VolumeError(path, "", "not a readable NIfTI-1 or NIfTI-2 file");
  checkDims(path, *nim);
  io::ElementType element = elementTypeOf(path, nim->datatype);
  std::vector<std::string> notes;
  Grid grid = gridOf(path, *nim, notes);
  io::FieldNames fields;
  fields.sizes = "dim";
  fields.spacings = "pixdim";
  fields.directions = nim->sform_code > 0 ? "srow_x" : "quatern_b";
  fields.origin = nim->sform_code > 0 ? "srow_x" : "qoffset_x";
  io::checkGrid(grid, path, fields);
  std::uint64_t count = io::checkedMul(io::checkedMul(std::uint64_t(grid.dims[0]), std::uint64_t(grid.dims[1]), path,
                                                      "dim"),
                                       std::uint64_t(grid.dims[2]), path, "dim");
  std::uint64_t bytes = io::checkAllocation(count, io::elementBytes(element), options, path, "dim", "the voxels");
  checkPayload(path, *nim, bytes);
  if (nifti_image_load(nim.get()) != 0 || !nim->data)
    throw VolumeError(path, "", "reading the voxel data failed (truncated or corrupt file)");

  io::Rescale rescale;
  if (std::isfinite(nim->scl_slope) && nim->scl_slope != 0 && std::isfinite(nim->scl_inter)) {
    rescale = {nim->scl_slope, nim->scl_inter};
    if (!rescale.identity())
      notes.push_back("scl_slope " + io::formatDouble(rescale.slope) + " and scl_inter " +
                      io::formatDouble(rescale.intercept) + " applied");
  }
  std::span<const std::byte> stored(static_cast<const std::byte*>(nim->data), std::size_t(bytes));
  Volume v = io::rescaledVolume(stored, element, grid, std::span(&rescale, 1), options, path);
  v.name = path.string();
  v.metadata.notes = notes;
  if (options.progress) options.progress(1.0);
  return v;
}

}  // namespace tilecast
