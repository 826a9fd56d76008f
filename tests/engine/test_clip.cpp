// Crop box and clip planes: only the kept region of the scene is drawn, in every mode and field
// (RenderSettings::crop, clipPlanes).
#include <catch2/catch.hpp>

#include <cmath>

#include "render_test_util.hpp"
#include "tilecast/engine.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

// The parameter interval [t0, t1] of o + t·d inside the slab lo ≤ n·p ≤ hi (n a unit vector).
void clipSlab(Vec3 o, Vec3 d, Vec3 n, double lo, double hi, double& t0, double& t1) {
  const double along = dot(n, d), at = dot(n, o);
  if (along == 0) {
    if (at < lo || at > hi) t0 = 1, t1 = 0;
    return;
  }
  const double ta = (lo - at) / along, tb = (hi - at) / along;
  t0 = std::max(t0, std::min(ta, tb));
  t1 = std::min(t1, std::max(ta, tb));
}

Image renderScene(const Scene& scene, const Camera& camera, const RenderSettings& s, ImageSize size) {
  return tilecast::render(scene, camera, s, size);
}

}  // namespace

TEST_CASE("X-ray through a rotated box, a crop box and oblique clip planes integrates the kept chord",
          "[engine][render][analytic][clip]") {
  // A homogeneous box of 20 × 24 × 24 mm on a rotated grid, its centre at c.
  Volume box = makeBox({20, 16, 12}, {1, 1.5, 2}, 1.0);
  const Vec3 c{7, -4, 3};
  Grid& g = box.grid();
  g.direction = rotation({1, 2, 3}, 25);
  g.originMm = c - g.worldFromVoxelLinear() * Vec3{9.5, 7.5, 5.5};
  box.updateRange();
  RenderSettings s;
  s.mode = BlendMode::Xray;
  s.muPerMm = 0.03;
  s.muZeroValue = 0;
  s.cropped = true;
  s.crop = {{c.x - 30, c.y - 6, c.z - 30}, {c.x + 7, c.y + 30, c.z + 30}};
  const Vec3 n1 = normalize({1, -1, 2}), n2{0, 0, -3};  // the second is not a unit vector
  s.clipPlanes = {{n1, dot(n1, c) - 5}, {n2, -3 * (c.z + 6)}};  // n1·p ≥ n1·c − 5; z ≤ c.z + 6
  const Vec3 eye = c + Vec3{150, 80, -120};
  Camera cam = Camera::lookAtCamera(eye, c, {0, 0, 1}, Projection::Orthographic);
  cam.orthoHeightMm = 48;
  const int w = 25, h = 21;
  const Vec3 f = normalize(c - eye), r = normalize(cross(f, {0, 0, 1})), u = cross(r, f);
  for (int tile : {16, 3}) {
    s.tileSize = tile;
    const Image img = render(box, TransferFunction(), cam, s, {w, h});
    int inBox = 0, kept = 0, cut = 0;
    for (int py = 0; py < h; ++py)
      for (int px = 0; px < w; ++px) {
        const double su = (2.0 * (px + 0.5) / w - 1) * 24.0 * w / h, sv = (1 - 2.0 * (py + 0.5) / h) * 24.0;
        const Vec3 o = eye + r * su + u * sv;
        double t0 = -1e30, t1 = 1e30, whole0 = -1e30, whole1 = 1e30;
        const Vec3 half{10, 12, 12};
        for (int a = 0; a < 3; ++a)
          clipSlab(o, f, g.direction.column(a), dot(g.direction.column(a), c) - half[a],
                   dot(g.direction.column(a), c) + half[a], t0, t1);
        inBox += t1 > t0;
        for (int a = 0; a < 3; ++a) {
          Vec3 axis{};
          axis[a] = 1;
          clipSlab(o, f, axis, s.crop.lo[a], s.crop.hi[a], t0, t1);
        }
        whole0 = t0, whole1 = t1;
        clipSlab(o, f, n1, dot(n1, c) - 5, 1e30, t0, t1);
        clipSlab(o, f, {0, 0, 1}, -1e30, c.z + 6, t0, t1);
        const double len = std::max(0.0, t1 - t0);
        kept += len > 0;
        cut += whole1 > whole0 && len < whole1 - whole0 - 1;
        INFO("tile " << tile << " pixel " << px << "," << py << " kept chord " << len);
        REQUIRE(img.valueAt(px, py) == Approx(std::exp(-0.03 * len)).epsilon(1e-5));
      }
    INFO(inBox << " rays meet the box, " << kept << " its kept part, " << cut << " are cut short by the planes");
    CHECK(kept > inBox / 3);
    CHECK(cut > inBox / 4);
  }
}

TEST_CASE("MIP of a sphere behind two clip planes: the kept half-ball, the background elsewhere",
          "[engine][render][analytic][clip]") {
  const int n = 48;
  Volume ball = makeSphere(n, 0.6, 1000, 100);  // radius 14.4 voxels of 1 mm, centred at 0
  const double radius = 0.6 * n / 2;
  RenderSettings s;
  s.mode = BlendMode::Mip;
  s.background = {0.25, 0.5, 0.75};
  // Keep x ≥ 0 (along the rays: a ray is kept whole or not at all) and z ≥ 5 (across them).
  s.clipPlanes = {{{1, 0, 0}, 0}, {{0, 0, 1}, 5}};
  const double height = 64;
  const int size = 65;
  const Image img = render(ball, TransferFunction(), orthoAlongZ(height), s, {size, size});
  const double capRadius = std::sqrt(radius * radius - 25);  // the ball's section at z = 5
  int inside = 0, outside = 0, dropped = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      const Vec3 p = orthoPixelPoint(px, py, size, size, height);
      const double rho = std::hypot(p.x, p.y);
      const bool inVolume = std::max(std::abs(p.x), std::abs(p.y)) < n / 2.0 - 0.6;
      INFO("pixel " << px << "," << py << " at " << p.x << "," << p.y);
      if (p.x < -0.01) {
        ++dropped;  // on the side the first plane drops: the ray is never sampled
        REQUIRE(img.pixel(px, py)[3] == 0.f);
        REQUIRE(img.pixel(px, py)[2] == 0.75f);
      } else if (p.x > 0.01 && rho < 0.8 * capRadius) {
        ++inside;
        REQUIRE(img.valueAt(px, py) == 1000.f);
      } else if (p.x > 0.01 && rho > capRadius + 2 && inVolume) {
        ++outside;  // the ball is there, but only in front of the second plane
        REQUIRE(img.valueAt(px, py) == 100.f);
      }
    }
  CHECK(inside > 100);
  CHECK(outside > 100);
  CHECK(dropped > 1000);
}

TEST_CASE("a crop box around the whole volume changes nothing; one beside it leaves only the background",
          "[engine][render][clip]") {
  const Volume head = makeSheppLogan(32);
  const TransferFunction tf = presetTransferFunction("ct-bone", head.range(), guessHuOffset(head));
  const Camera camera = Camera::orbit(head.grid(), 30, 20);
  for (BlendMode mode : {BlendMode::Composite, BlendMode::Mip, BlendMode::Xray, BlendMode::Iso}) {
    RenderSettings s;
    s.mode = mode;
    s.stepMm = 0.9;
    s.isoValue = 0.5 * (head.range().lo + head.range().hi);
    const Image plain = render(head, tf, camera, s, {40, 36});
    // The phantom's grid is axis-aligned: its cell box in world space is two corners.
    const Bounds3 vb = head.grid().voxelBounds();
    const Bounds3 b{head.grid().worldFromVoxel(vb.lo), head.grid().worldFromVoxel(vb.hi)};
    RenderSettings around = s;
    around.cropped = true;
    around.crop = {b.lo - Vec3{1, 1, 1}, b.hi + Vec3{1, 1, 1}};
    around.clipPlanes = {{{0, 1, 0}, b.lo.y - 5}};
    INFO("mode " << toString(mode));
    CHECK(bitEqual(render(head, tf, camera, around, {40, 36}), plain));
    RenderSettings beside = s;
    beside.cropped = true;
    beside.crop = {{b.hi.x + 1, b.lo.y, b.lo.z}, {b.hi.x + 20, b.hi.y, b.hi.z}};
    RenderStats stats;
    const Image none = render(head, tf, camera, beside, {40, 36}, &stats);
    for (int y = 0; y < 36; ++y)
      for (int x = 0; x < 40; ++x) REQUIRE(none.pixel(x, y)[3] == 0.f);
    CHECK(stats.samples == 0);
  }
}

TEST_CASE("clipped frames: skipping stays exact, and frames are the same on any threads, tiles and schedule",
          "[engine][render][invariance][clip]") {
  auto ct = std::make_shared<const Volume>(makeSheppLogan(32));
  Volume doseVolume = *ct;  // a second field on a grid offset by a fraction of a voxel
  doseVolume.grid().originMm = doseVolume.grid().originMm + Vec3{1.3, -0.7, 2.1};
  Scene single = Scene::single(ct, presetTransferFunction("ct-bone", ct->range(), guessHuOffset(*ct)), "ct");
  Scene fused = single;
  fused.add({"dose", FieldKind::Dose, std::make_shared<const Volume>(std::move(doseVolume)), {}});
  const Camera camera = Camera::orbit(ct->grid(), 40, 15);
  const ImageSize size{46, 38};
  const Vec3 centre = ct->grid().centreMm();
  for (const Scene* scene : {&single, &fused}) {
    RenderSettings s;
    s.stepMm = 0.8;
    s.ertAlpha = 0.99;
    s.dose.prescriptionGy = 30;
    s.dose.opacityPerMm = 1;
    s.cropped = true;
    s.crop = {centre - Vec3{40, 12, 40}, centre + Vec3{40, 40, 8}};
    s.clipPlanes = {{{1, 1, 0.5}, dot(Vec3{1, 1, 0.5}, centre) - 4}};
    s.threads = 1;
    const Image base = renderScene(*scene, camera, s, size);
    RenderSettings unclipped = s;
    unclipped.cropped = false;
    unclipped.clipPlanes.clear();
    INFO("fields " << scene->size());
    CHECK_FALSE(bitEqual(renderScene(*scene, camera, unclipped, size), base));
    RenderSettings noSkip = s;
    noSkip.skipEmptySpace = false;
    CHECK(bitEqual(renderScene(*scene, camera, noSkip, size), base));
    RenderSettings wide = s;
    wide.threads = 2;
    wide.tileSize = 5;
    CHECK(bitEqual(renderScene(*scene, camera, wide, size), base));
    Engine engine(*scene, EngineOptions{2});
    for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
      INFO("scheduler " << int(sched));
      CHECK(bitEqual(progressiveFrame(engine, *scene, camera, s, size, sched), base));
    }
  }
}

TEST_CASE("a clipped frame at the quality target agrees with the reference renderer", "[engine][reference][clip]") {
  const Volume head = makeSheppLogan(40);
  const TransferFunction tf = presetTransferFunction("ct-glass", head.range(), guessHuOffset(head));
  const Camera camera = Camera::orbit(head.grid(), 25, 30);
  RenderSettings s;  // the quality control chooses the step
  const Vec3 centre = head.grid().centreMm();
  s.clipPlanes = {{{0, -1, 0}, -centre.y}, {{1, 0, 1}, dot(Vec3{1, 0, 1}, centre) - 10}};
  const Image fast = render(head, tf, camera, s, {48, 48});
  const Image ref = renderReference(head, tf, camera, s, {48, 48});
  CHECK(compareImages(fast, ref).psnrDb >= 40);
  RenderSettings whole;
  CHECK(compareImages(render(head, tf, camera, whole, {48, 48}), fast).psnrDb < 40);  // the cut shows
}

TEST_CASE("crop boxes and clip planes that cannot be rendered are refused by name", "[engine][render][clip]") {
  const Volume head = makeSheppLogan(16);
  const TransferFunction tf = presetTransferFunction("ct-bone", head.range(), guessHuOffset(head));
  const Camera camera = Camera::orbit(head.grid(), 0, 0);
  auto refusal = [&](const RenderSettings& s) {
    try {
      render(head, tf, camera, s, {8, 8});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  RenderSettings s;
  s.cropped = true;
  s.crop = {{0, 0, 0}, {0, 10, 10}};
  CHECK_THAT(refusal(s), Catch::StartsWith("crop:") && Catch::Contains("X0 < X1"));
  s.crop = {{0, 0, 0}, {10, 10, NAN}};
  CHECK_THAT(refusal(s), Catch::StartsWith("crop:") && Catch::Contains("finite"));
  RenderSettings c;
  c.clipPlanes = {{{0, 0, 1}, 0}, {{0, 0, 0}, 1}};
  CHECK_THAT(refusal(c), Catch::StartsWith("clip: plane 2") && Catch::Contains("zero normal"));
  c.clipPlanes.assign(kMaxClipPlanes + 1, ClipPlane{{0, 0, 1}, 0});
  CHECK_THAT(refusal(c), Catch::StartsWith("clip: at most 6"));
  c.clipPlanes = {{{0, INFINITY, 1}, 0}};
  CHECK_THAT(refusal(c), Catch::StartsWith("clip: plane 1") && Catch::Contains("finite"));
}
