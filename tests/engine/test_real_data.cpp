// Renders of the real CT head, checked against an independent projection of its voxels.
#include <catch2/catch.hpp>

#include <filesystem>

#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

std::filesystem::path dataDir() {
  if (const char* env = std::getenv("TILECAST_DATA")) return env;
  return TILECAST_SHARED_DATA;
}

}  // namespace

TEST_CASE("the CT head's ct-bone silhouette is where a MIP of its voxels puts it", "[engine][render][data]") {
  auto file = dataDir() / "ct-head" / "CThead_256x256x113_int16_BE.raw.nhdr";
  if (!std::filesystem::exists(file)) {
    WARN("skipped: " << file << " not found (set TILECAST_DATA to the shared data folder)");
    return;
  }
  Volume head = loadVolume(file);
  const Grid& g = head.grid();
  REQUIRE(g.dims == std::array<std::int64_t, 3>{256, 256, 113});
  TransferFunction tf = presetTransferFunction("ct-bone", head.range(), guessHuOffset(head));

  // Orthographic view along the grid's view direction (voxel axis j), slice 0 at the top.
  Camera cam = Camera::orbit(g, 0, 0, 1, Projection::Orthographic);
  cam.orthoHeightMm = 240;
  const int size = 192;
  RenderSettings s;
  s.threads = 2;
  Image img = render(head, tf, cam, s, {size, size});

  // Independent silhouette: a column of voxels is "bone" if its maximum reaches the value where
  // ct-bone becomes clearly opaque. Each pixel's parallel ray maps to one (i, k) column.
  double boneValue = 0;
  for (double v = head.range().lo; v < head.range().hi; v += 1)
    if (tf.alpha(v) >= 0.2) { boneValue = v; break; }
  REQUIRE(boneValue > 0);
  Vec3 f = normalize(cam.lookAt - cam.eye), r = normalize(cross(f, cam.up)), u = cross(r, f);
  int agree = 0, both = 0, either = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      double su = (2.0 * (px + 0.5) / size - 1) * 120, sv = (1 - 2.0 * (py + 0.5) / size) * 120;
      Vec3 ijk = g.voxelFromWorld(cam.eye + r * su + u * sv);
      auto i = std::llround(ijk.x), k = std::llround(ijk.z);
      bool mipBone = false;
      if (i >= 0 && i < g.dims[0] && k >= 0 && k < g.dims[2])
        for (std::int64_t j = 0; j < g.dims[1] && !mipBone; ++j) mipBone = head.value(i, j, k) >= boneValue;
      bool rendered = img.pixel(px, py)[3] > 0.5f;
      agree += mipBone == rendered;
      both += mipBone && rendered;
      either += mipBone || rendered;
    }
  double iou = double(both) / either;
  INFO("agreement " << double(agree) / (size * size) << ", IoU " << iou);
  CHECK(either > size * size / 10);  // the skull covers a good part of the view
  CHECK(iou > 0.9);
  CHECK(double(agree) / (size * size) > 0.97);

  // Upright: the top of the skull (slice 0) is in the upper half of the image, the neck below.
  int topRows = 0, bottomRows = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px)
      if (img.pixel(px, py)[3] > 0.5f) (py < size / 2 ? topRows : bottomRows)++;
  CHECK(topRows > bottomRows);
}

TEST_CASE("the CT head keeps its 1:1:2 aspect on screen", "[engine][render][data]") {
  auto file = dataDir() / "ct-head" / "CThead_256x256x113_int16_BE.raw.nhdr";
  if (!std::filesystem::exists(file)) {
    WARN("skipped: " << file << " not found");
    return;
  }
  Volume head = loadVolume(file);
  RenderSettings s;
  s.mode = BlendMode::Mip;
  s.window = {500, 501};  // any voxel above air shows as white
  Camera cam = Camera::orbit(head.grid(), 0, 0, 1, Projection::Orthographic);
  cam.orthoHeightMm = 300;
  const int size = 300;  // 1 mm per pixel
  Image img = render(head, TransferFunction(), cam, s, {size, size});
  // The volume's footprint (any pixel whose ray met it) is 256 mm wide and 113 × 2 = 226 mm tall.
  int minX = size, maxX = -1, minY = size, maxY = -1;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (img.pixel(x, y)[3] > 0) {
        minX = std::min(minX, x); maxX = std::max(maxX, x);
        minY = std::min(minY, y); maxY = std::max(maxY, y);
      }
  CHECK(maxX - minX + 1 == Approx(256).margin(1));
  CHECK(maxY - minY + 1 == Approx(226).margin(1));
}
