// The SIMD targets (Highway's run-time dispatch) against the scalar code: every target this CPU
// has renders every scene bit for bit as the scalar sampler does, for every voxel type, blend
// mode, shading and lighting, including the volume's faces and shapes the kernels do not take.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>

#include "tilecast/simd.hpp"
#include "tilecast/tilecast.hpp"

using namespace tilecast;

namespace {

// A volume of `type` with smooth structure, sharp edges and noise, so that every interpolation
// weight and gradient direction occurs; values span the type's useful range.
Volume texturedVolume(std::array<std::int64_t, 3> dims, VoxelType type, std::uint32_t seed) {
  Grid g;
  g.dims = dims;
  g.spacingMm = {0.9, 1.1, 1.7};
  Volume v(g, type);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  const double scale = type == VoxelType::U8 ? 250 : type == VoxelType::F32 ? 1.0 : 3000;
  const double offset = type == VoxelType::I16 ? -1000 : 0;
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const double x = (double(i) + 0.5) / double(dims[0]) - 0.5, y = (double(j) + 0.5) / double(dims[1]) - 0.5,
                     z = (double(k) + 0.5) / double(dims[2]) - 0.5;
        const double r = std::sqrt(x * x + y * y + z * z);
        double u = r < 0.3 ? 0.9 - r : (r < 0.45 ? 0.35 + 0.2 * std::sin(17 * x) : 0.02);
        u = std::clamp(u + noise(rng), 0.0, 1.0);
        const double value = offset + scale * u;
        const std::int64_t at = i + dims[0] * (j + dims[1] * k);
        switch (type) {
          case VoxelType::U8: v.voxels<std::uint8_t>()[std::size_t(at)] = std::uint8_t(std::lround(value)); break;
          case VoxelType::I16: v.voxels<std::int16_t>()[std::size_t(at)] = std::int16_t(std::lround(value)); break;
          case VoxelType::U16: v.voxels<std::uint16_t>()[std::size_t(at)] = std::uint16_t(std::lround(value)); break;
          case VoxelType::F32: v.voxels<float>()[std::size_t(at)] = float(value); break;
        }
      }
  v.updateRange();
  return v;
}

struct Case {
  const char* name;
  RenderSettings settings;
  std::string preset;  // empty: the default transfer function; "visible": no value transparent
};

std::vector<Case> cases() {
  std::vector<Case> out;
  auto add = [&](const char* name, auto edit, std::string preset = {}) {
    Case c{name, {}, std::move(preset)};
    c.settings.stepMm = 0.7;
    c.settings.threads = 2;
    edit(c.settings);
    out.push_back(c);
  };
  add("composite, shaded", [](RenderSettings&) {});
  add("composite, unshaded", [](RenderSettings& s) { s.shade = false; });
  add("composite, glass, no termination", [](RenderSettings& s) { s.ertAlpha = 1; }, "ct-glass");
  add("composite, bone (voxel cells)", [](RenderSettings&) {}, "ct-bone");
  add("composite, every value visible (values with gradients)", [](RenderSettings&) {}, "visible");
  add("composite, every value visible, step 0.93", [](RenderSettings& s) { s.stepMm = 0.93; }, "visible");
  add("composite, bone, unshaded", [](RenderSettings& s) { s.shade = false; }, "ct-bone");
  add("composite, shininess 7.5 (powf)", [](RenderSettings& s) { s.lighting.shininess = 7.5; });
  add("composite, quality-chosen step", [](RenderSettings& s) { s.stepMm = 0; });
  add("composite, no skipping", [](RenderSettings& s) { s.skipEmptySpace = false; });
  add("composite, pre-integrated", [](RenderSettings& s) { s.preIntegrate = true; });
  add("mip", [](RenderSettings& s) { s.mode = BlendMode::Mip; });
  add("xray", [](RenderSettings& s) { s.mode = BlendMode::Xray; });
  add("iso, shaded", [](RenderSettings& s) { s.mode = BlendMode::Iso; });
  return out;
}

Image renderWith(const std::string& target, const Volume& v, const Case& c, const Camera& camera) {
  setSimdTarget(target);
  auto shared = std::make_shared<const Volume>(v);
  const ValueRange r = v.range();
  TransferFunction tf = c.preset.empty()       ? defaultTransferFunction(v)
                        : c.preset == "visible" ? TransferFunction({{r.lo, {0.9, 0.5, 0.3}}, {r.hi, {1, 1, 0.9}}},
                                                                   {{r.lo, 0.02}, {r.hi, 0.4}})
                                                : presetTransferFunction(c.preset, r, guessHuOffset(v));
  RenderSettings s = c.settings;
  if (s.mode == BlendMode::Iso) s.isoValue = 0.5 * (v.range().lo + v.range().hi);
  return render(Scene::single(shared, tf), camera, s, {48, 40});
}

bool sameBits(const Image& a, const Image& b) {
  return a.rgba.size() == b.rgba.size() && std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

// Restores the target chosen before the test (TILECAST_SIMD's, when the suite runs on another
// target), whatever the test does.
struct RestoreTarget {
  std::string before = simdTarget();
  ~RestoreTarget() { setSimdTarget(before); }
};

}  // namespace

TEST_CASE("the SIMD targets are listed best first and end with scalar", "[simd]") {
  RestoreTarget restore;
  const auto targets = simdTargets();
  REQUIRE(!targets.empty());
  CHECK(targets.back() == "scalar");
  CHECK(std::count(targets.begin(), targets.end(), "scalar") == 1);
  if (!std::getenv("TILECAST_SIMD")) CHECK(simdTarget() == targets.front());  // the best, unless asked otherwise
  for (const std::string& t : targets) {
    setSimdTarget(t);
    CHECK(simdTarget() == t);
  }
  setSimdTarget("best");
  CHECK(simdTarget() == targets.front());
}

TEST_CASE("an unknown SIMD target is refused, naming the ones there are", "[simd]") {
  RestoreTarget restore;
  const std::string before = simdTarget();
  try {
    setSimdTarget("neon9000");
    FAIL("accepted an unknown target");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::Contains("neon9000") && Catch::Contains("scalar"));
  }
  CHECK(simdTarget() == before);
}

TEST_CASE("every SIMD target renders every scene bit for bit as the scalar code does", "[simd][invariance]") {
  RestoreTarget restore;
  const auto targets = simdTargets();
  INFO("targets: " << targets.size());
  int compared = 0;
  struct Shape {
    std::array<std::int64_t, 3> dims;
    const char* what;
  };
  // The last shapes are ones a kernel does not take (the scalar code runs for them): they must
  // still agree.
  for (Shape shape : {Shape{{37, 29, 23}, "odd sizes"}, Shape{{16, 16, 16}, "a cube"}, Shape{{3, 9, 7}, "3 wide"},
                      Shape{{1, 12, 10}, "one voxel wide"}, Shape{{12, 1, 10}, "one voxel high"}}) {
    for (VoxelType type : {VoxelType::U8, VoxelType::I16, VoxelType::U16, VoxelType::F32}) {
      const Volume v = texturedVolume(shape.dims, type, 7);
      // Outside, grazing and inside the volume, so that rays clamp at every face.
      for (const Camera& camera : {Camera::orbit(v.grid(), 31, 17, 1.2), Camera::orbit(v.grid(), 0, 0, 3.5),
                                   Camera::orbit(v.grid(), 90, 45, 0.6)}) {
        for (const Case& c : cases()) {
          const Image scalar = renderWith("scalar", v, c, camera);
          for (const std::string& t : targets) {
            if (t == "scalar") continue;
            INFO(shape.what << ", " << toString(type) << ", " << c.name << ", target " << t);
            CHECK(sameBits(renderWith(t, v, c, camera), scalar));
            ++compared;
          }
        }
      }
    }
  }
  if (compared == 0) WARN("this CPU or build has no SIMD target: only the scalar code ran");
}
