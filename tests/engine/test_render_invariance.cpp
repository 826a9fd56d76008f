// Properties that must hold exactly: thread count, tiling and image-size edge cases.
#include <catch2/catch.hpp>

#include <cstring>

#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

const Volume& phantom() {
  static const Volume v = makeSheppLogan(48);
  return v;
}

}  // namespace

TEST_CASE("images are bit-identical whatever the thread count and tile size", "[engine][render][invariance]") {
  const Volume& v = phantom();
  TransferFunction tf = presetTransferFunction("ct-bone", v.range(), guessHuOffset(v));
  Camera cam = Camera::orbit(v.grid(), 30, 20, 1.2);
  for (BlendMode mode : {BlendMode::Composite, BlendMode::Mip, BlendMode::Xray, BlendMode::Iso}) {
    RenderSettings s;
    s.mode = mode;
    s.isoValue = 500;
    s.threads = 1;
    s.tileSize = 16;
    Image reference = render(v, tf, cam, s, {67, 45});
    for (int threads : {2, 3, 8}) {
      for (int tile : {1, 7, 16, 64}) {
        s.threads = threads;
        s.tileSize = tile;
        INFO("mode " << int(mode) << " threads " << threads << " tile " << tile);
        REQUIRE(bitEqual(reference, render(v, tf, cam, s, {67, 45})));
      }
    }
  }
}

TEST_CASE("image sizes: 1x1, odd and non-square share the centre ray", "[engine][render][invariance]") {
  const Volume& v = phantom();
  TransferFunction tf = presetTransferFunction("ct-bone", v.range(), guessHuOffset(v));
  Camera cam = Camera::orbit(v.grid(), 10, 5, 1);
  RenderSettings s;
  s.tileSize = 8;
  s.qualityDb = 0;  // one fixed step: the quality control would judge each image size on its own pixels
  Image one = render(v, tf, cam, s, {1, 1});
  REQUIRE(one.width == 1);
  // The centre pixel of any odd-sized image looks along the same ray as a 1×1 image.
  for (ImageSize size : {ImageSize{3, 3}, ImageSize{17, 9}, ImageSize{9, 17}, ImageSize{1, 101}, ImageSize{101, 1}}) {
    Image img = render(v, tf, cam, s, size);
    REQUIRE(img.width == size.width);
    REQUIRE(img.height == size.height);
    INFO(size.width << "x" << size.height);
    CHECK(std::memcmp(img.pixel(size.width / 2, size.height / 2), one.pixel(0, 0), 4 * sizeof(float)) == 0);
  }
  // Non-square images widen the view, they do not stretch it: the middle row of a 2:1 image
  // matches the middle row of a 1:1 image over the columns the two share.
  cam.projection = Projection::Orthographic;
  Image square = render(v, tf, cam, s, {33, 33});
  Image wide = render(v, tf, cam, s, {67, 33});
  for (int x = 0; x < 33; ++x)
    for (int c = 0; c < 4; ++c) CHECK(square.pixel(x, 16)[c] == Approx(wide.pixel(x + 17, 16)[c]).margin(1e-3));
}

TEST_CASE("no pixel is NaN or outside [0, 1]", "[engine][render][invariance]") {
  const Volume& v = phantom();
  Camera cam = Camera::orbit(v.grid(), 45, 30, 1);
  for (const auto& name : presetNames()) {
    TransferFunction tf = presetTransferFunction(name, v.range(), guessHuOffset(v));
    for (bool preint : {false, true}) {
      RenderSettings s;
      s.preIntegrate = preint;
      Image img = render(v, tf, cam, s, {32, 32});
      for (float c : img.rgba) {
        INFO(name << " preint " << preint);
        REQUIRE(c >= 0.f);
        REQUIRE(c <= 1.f);
      }
    }
  }
}

TEST_CASE("empty-space skipping changes no pixel and saves samples", "[engine][render][invariance][skip]") {
  const Volume& v = phantom();
  // A float copy with NaN holes: cells holding a NaN must never be skipped.
  Volume holes(v.grid(), VoxelType::F32);
  for (std::int64_t k = 0; k < v.grid().dims[2]; ++k)
    for (std::int64_t j = 0; j < v.grid().dims[1]; ++j)
      for (std::int64_t i = 0; i < v.grid().dims[0]; ++i)
        holes.setValue(i, j, k, (i * 7 + j * 3 + k) % 97 == 0 ? NAN : v.value(i, j, k));
  holes.updateRange();
  // Besides the presets, a function whose first point is the foot of its ramp: its table starts
  // there, and everything below reads the table's first entry alone.
  std::vector<std::string> names = presetNames();
  names.push_back("foot");
  const TransferFunction foot({{300, {1, 0.9, 0.8}}, {1500, {1, 1, 1}}}, {{300, 0}, {500, 0.5}, {1500, 0.95}});
  for (const Volume* vol : {&v, static_cast<const Volume*>(&holes)})
    for (const std::string& name : names)
      for (bool shade : {true, false})
        for (bool preint : {false, true})
          for (int cell : {2, 5, 8, 16}) {
            TransferFunction tf = name == "foot" ? foot : presetTransferFunction(name, vol->range(), guessHuOffset(*vol));
            Camera cam = Camera::orbit(vol->grid(), 35, 25, 1.3);
            RenderSettings s;
            s.shade = shade;
            s.preIntegrate = preint;
            s.macrocellSize = cell;
            RenderStats with, without;
            Image a = render(*vol, tf, cam, s, {41, 33}, &with);
            s.skipEmptySpace = false;
            Image b = render(*vol, tf, cam, s, {41, 33}, &without);
            INFO(name << " shade " << shade << " preint " << preint << " cell " << cell
                      << (vol == &holes ? " (NaN holes)" : ""));
            REQUIRE(bitEqual(a, b));
            REQUIRE(with.samples <= without.samples);
            // Fine cells on the 48³ phantom skip its air and brain (16-voxel cells are too coarse).
            if ((name == "ct-bone" || name == "foot") && vol == &v && cell <= 8) CHECK(with.samples < without.samples / 2);
          }
}

TEST_CASE("MIP, MinIP, iso and X-ray skip cells by their value range, changing no pixel", "[engine][render][invariance][skip]") {
  const Volume& v = phantom();
  // NaN and infinities in a float copy: their cells must never be skipped wrongly.
  Volume odd(v.grid(), VoxelType::F32);
  for (std::int64_t k = 0; k < v.grid().dims[2]; ++k)
    for (std::int64_t j = 0; j < v.grid().dims[1]; ++j)
      for (std::int64_t i = 0; i < v.grid().dims[0]; ++i) {
        const std::int64_t h = (i * 7 + j * 3 + k) % 101;
        odd.setValue(i, j, k, h == 0 ? NAN : h == 1 ? INFINITY : h == 2 ? -INFINITY : v.value(i, j, k));
      }
  odd.updateRange();
  const TransferFunction tf = presetTransferFunction("grayscale", v.range());
  for (const Volume* vol : {&v, static_cast<const Volume*>(&odd)})
    for (BlendMode mode : {BlendMode::Mip, BlendMode::MinIp, BlendMode::Iso, BlendMode::Xray, BlendMode::Average})
      for (int cell : {2, 5, 8}) {
        const Camera cam = Camera::orbit(vol->grid(), 35, 25, 1.3);
        RenderSettings s;
        s.mode = mode;
        s.macrocellSize = cell;
        s.isoValue = 400;  // bone of the HU phantom
        RenderStats with, without;
        Image a = render(*vol, tf, cam, s, {41, 33}, &with);
        s.skipEmptySpace = false;
        Image b = render(*vol, tf, cam, s, {41, 33}, &without);
        INFO(toString(mode) << " cell " << cell << (vol == &odd ? " (NaN and infinities)" : ""));
        REQUIRE(bitEqual(a, b));
        REQUIRE(with.samples <= without.samples);
        // The phantom's air lies at its minimum (X-ray's zero) and below the iso value; a MIP
        // that has met the skull passes over the darker brain.
        if (vol == &v && mode != BlendMode::MinIp && mode != BlendMode::Average)
          CHECK(with.samples < without.samples * 9 / 10);
      }
}

TEST_CASE("mutating a volume drops its derived data (no stale macrocells)", "[engine][render][skip]") {
  Volume v = makeBox({16, 16, 16}, {1, 1, 1}, 0.0);
  TransferFunction tf({{0, {1, 1, 1}}}, {{0, 0.0}, {100, 0.0}, {101, 1.0}});
  Camera cam = Camera::orbit(v.grid(), 0, 0, 1);
  RenderSettings s;
  s.shade = false;
  CHECK(render(v, tf, cam, s, {9, 9}).pixel(4, 4)[3] == 0.f);  // builds the macrocells: all empty
  for (std::int64_t k = 6; k < 10; ++k)
    for (std::int64_t j = 6; j < 10; ++j)
      for (std::int64_t i = 6; i < 10; ++i) v.setValue(i, j, k, 1000);
  v.updateRange();
  CHECK(render(v, tf, cam, s, {9, 9}).pixel(4, 4)[3] > 0.9f);
  // The same through the typed span.
  for (float& x : v.voxels<float>()) x = 0;
  v.updateRange();
  CHECK(render(v, tf, cam, s, {9, 9}).pixel(4, 4)[3] == 0.f);
}
