// Scenes of several fields: a dose (or a second scalar field) on its own grid drawn over the
// first field in composite mode, per ARCHITECTURE.md "Scenes and fields".
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "render_test_util.hpp"
#include "setup/frame_setup.hpp"
#include "tilecast/engine.hpp"
#include "tilecast/quality.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

// Trilinear interpolation in double, clamped to the edge, written out again so that the test does
// not share the engine's code.
double trilinear(const Volume& v, Vec3 q) {
  const auto& d = v.grid().dims;
  std::int64_t lo[3], hi[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const double x = std::min(std::max(q[a], 0.0), double(d[a] - 1));
    lo[a] = std::min<std::int64_t>(std::int64_t(std::floor(x)), std::max<std::int64_t>(d[a] - 2, 0));
    hi[a] = std::min<std::int64_t>(lo[a] + 1, d[a] - 1);
    f[a] = x - double(lo[a]);
  }
  double sum = 0;
  for (int c = 0; c < 8; ++c) {
    const std::int64_t i = c & 1 ? hi[0] : lo[0], j = c & 2 ? hi[1] : lo[1], k = c & 4 ? hi[2] : lo[2];
    const double w = (c & 1 ? f[0] : 1 - f[0]) * (c & 2 ? f[1] : 1 - f[1]) * (c & 4 ? f[2] : 1 - f[2]);
    sum += w * v.value(i, j, k);
  }
  return sum;
}

// A dose of random values in [1, 70] Gy on a grid of its own spacing and orientation.
Volume randomDose(Grid grid, std::uint32_t seed) {
  Volume dose(grid, VoxelType::F32);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gy(1, 70);
  for (std::int64_t k = 0; k < grid.dims[2]; ++k)
    for (std::int64_t j = 0; j < grid.dims[1]; ++j)
      for (std::int64_t i = 0; i < grid.dims[0]; ++i) dose.setValue(i, j, k, gy(rng));
  dose.updateRange();
  return dose;
}

// The Shepp–Logan head, and a dose blob of up to 60 Gy on a rotated grid offset by a fraction of
// a voxel, reaching beyond the head on one side.
struct PlanScene {
  std::shared_ptr<const Volume> ct, dose;
  Scene scene;
};

const PlanScene& plan() {
  static const PlanScene p = [] {
    PlanScene s;
    s.ct = std::make_shared<const Volume>(makeSheppLogan(32));
    Grid g;
    g.dims = {20, 18, 16};
    g.spacingMm = {5, 5.5, 6};
    g.direction = rotation({1, 2, 3}, 20);
    g.hasPatientSpace = true;
    g.originMm = s.ct->grid().centreMm() - g.worldFromVoxelLinear() * Vec3{7.63, 9.37, 6.5};
    Volume dose(g, VoxelType::F32);
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const Vec3 d = g.worldFromVoxel({double(i), double(j), double(k)}) - (s.ct->grid().centreMm() + Vec3{20, 10, 0});
          dose.setValue(i, j, k, 60 * std::exp(-dot(d, d) / (2 * 30.0 * 30.0)));
        }
    s.dose = shared(std::move(dose));
    s.scene = Scene::single(s.ct, presetTransferFunction("ct-bone", s.ct->range(), guessHuOffset(*s.ct)), "ct");
    s.scene.add({"dose", FieldKind::Dose, s.dose, {}});
    return s;
  }();
  return p;
}

// A transparent CT box [−4, 4]³ mm inside a dose box [−6, 6]³ of `gy` everywhere: every ray along
// z crosses 8 mm of dose, whatever the step.
Scene doseSlab(double gy) {
  Volume ct = makeBox({8, 8, 8}, {1, 1, 1}, 0.0);
  ct.grid().originMm = {-3.5, -3.5, -3.5};
  Volume dose = makeBox({12, 12, 12}, {1, 1, 1}, gy);
  dose.grid().originMm = {-5.5, -5.5, -5.5};
  Scene scene = Scene::single(shared(std::move(ct)), constantTf({1, 1, 1}, 0.0), "ct");
  scene.add({"dose", FieldKind::Dose, shared(std::move(dose)), {}});
  return scene;
}

// Every pixel of `img` has opacity `alpha` (relative `alphaEpsilon`) and colour alpha · rgb
// (within `colourMargin`).
void checkUniform(const Image& img, double alpha, Vec3 rgb, double alphaEpsilon, double colourMargin) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* px = img.pixel(x, y);
      CHECK(px[3] == Approx(alpha).epsilon(alphaEpsilon));
      for (int c = 0; c < 3; ++c) CHECK(px[c] == Approx(alpha * rgb[c]).margin(colourMargin));
    }
}

RenderSettings fixedSampling(double stepMm) {
  RenderSettings s;
  s.stepMm = stepMm;
  s.ertAlpha = 0.99;
  s.dose.prescriptionGy = 50;
  s.dose.opacityPerMm = 0.08;
  return s;
}

}  // namespace

TEST_CASE("a dose sample is the trilinear interpolation of the dose voxels at the sample's world point",
          "[engine][fusion]") {
  // A CT grid turned about z, a dose grid of other spacing and orientation, offset from the CT's
  // voxels by 0.37 of its own voxel.
  Grid ctGrid;
  ctGrid.dims = {14, 12, 10};
  ctGrid.spacingMm = {1.0, 1.25, 2.0};
  ctGrid.direction = rotation({0, 0, 1}, 30);
  ctGrid.originMm = {-6, -7, -9};
  ctGrid.hasPatientSpace = true;
  Grid doseGrid;
  doseGrid.dims = {7, 6, 6};
  doseGrid.spacingMm = {2.5, 2.5, 3.0};
  doseGrid.direction = rotation({1, 1, 0}, -10);
  doseGrid.originMm = ctGrid.originMm + doseGrid.worldFromVoxelLinear() * Vec3{0.37, 0.37, 0.37};
  doseGrid.hasPatientSpace = true;
  const auto ct = shared(makeRamp({14, 12, 10}, {1.0, 1.25, 2.0}, {1, 2, 3}, 0));
  Volume ctPlaced = *ct;
  ctPlaced.grid() = ctGrid;
  Scene scene = Scene::single(shared(std::move(ctPlaced)), constantTf({1, 1, 1}, 0.1), "ct");
  const auto dose = shared(randomDose(doseGrid, 7));
  scene.add({"dose", FieldKind::Dose, dose, {}});
  RenderSettings s = resolveSettings(fixedSampling(0.5), scene, {8, 8});
  const detail::FrameSetup f = detail::makeFrameSetup(scene, Camera::orbit(ctGrid, 0, 0), s, {8, 8});
  REQUIRE(f.overlays.size() == 1);
  const detail::OverlayField& o = f.overlays[0];

  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(-0.5f, 13.5f), uy(-0.5f, 11.5f), uz(-0.5f, 9.5f);
  const Bounds3 box = doseGrid.voxelBounds();
  int inside = 0, outside = 0;
  for (int n = 0; n < 4000; ++n) {
    const detail::Vec3f p{ux(rng), uy(rng), uz(rng)};  // a sample position as the ray march holds it
    const Vec3 world = ctGrid.worldFromVoxel({double(p.x), double(p.y), double(p.z)});
    const Vec3 q = doseGrid.voxelFromWorld(world);
    const bool in = q.x >= box.lo.x && q.x <= box.hi.x && q.y >= box.lo.y && q.y <= box.hi.y && q.z >= box.lo.z &&
                    q.z <= box.hi.z;
    const Vec3 mine = o.voxelOf(p);
    INFO("point " << p.x << ", " << p.y << ", " << p.z);
    CHECK(length(mine - q) < 1e-9);
    const double margin = 1e-9;  // a point this close to the box's face may fall either way
    const bool nearFace = std::fabs(q.x - box.lo.x) < margin || std::fabs(q.x - box.hi.x) < margin ||
                          std::fabs(q.y - box.lo.y) < margin || std::fabs(q.y - box.hi.y) < margin ||
                          std::fabs(q.z - box.lo.z) < margin || std::fabs(q.z - box.hi.z) < margin;
    if (!nearFace) CHECK(o.inside(mine) == in);
    if (!in) {
      ++outside;
      continue;
    }
    ++inside;
    const double expected = trilinear(*dose, q);
    CHECK(std::fabs(double(o.valueAt(mine)) - expected) <= 1e-6 * std::fabs(expected));
  }
  CHECK(inside > 500);
  CHECK(outside > 500);
}

TEST_CASE("a dose that is transparent everywhere leaves the image as it was, bit for bit", "[engine][fusion]") {
  const PlanScene& p = plan();
  Scene faint = Scene::single(p.ct, p.scene.primary().transferFunction, "ct");
  Volume low = *p.dose;
  for (float& v : low.voxels<float>()) v *= 4.9f / 60;  // below 10 % of 50 Gy everywhere
  low.updateRange();
  faint.add({"dose", FieldKind::Dose, shared(std::move(low)), {}});
  const Scene alone = Scene::single(p.ct, p.scene.primary().transferFunction, "ct");
  const Camera camera = Camera::orbit(p.ct->grid(), 30, 20);
  for (auto style : {DoseRendering::Style::Colormap, DoseRendering::Style::Isodose})
    for (bool shade : {true, false})
      for (bool skip : {true, false})
        for (bool chosen : {true, false}) {
          RenderSettings s = chosen ? RenderSettings{} : fixedSampling(1.5);
          s.dose.prescriptionGy = 50;
          s.dose.style = style;
          s.shade = shade;
          s.skipEmptySpace = skip;
          INFO("style " << toString(style) << " shade " << shade << " skip " << skip << " chosen " << chosen);
          const Image a = render(faint, camera, s, {40, 36});
          const Image b = render(alone, camera, s, {40, 36});
          CHECK(chooseSampling(faint, s, camera, {40, 36}).stepMm == chooseSampling(alone, s, camera, {40, 36}).stepMm);
          CHECK(bitEqual(a, b));
        }
}

TEST_CASE("a homogeneous dose alone integrates to Beer–Lambert's closed form", "[engine][fusion][analytic]") {
  for (auto [style, gy, sigma, rgb] :
       {std::tuple{DoseRendering::Style::Isodose, 60.0, 0.1 * std::pow(1.07, 4), Vec3{1, 0.1, 0.05}},
        std::tuple{DoseRendering::Style::Isodose, 41.0, 0.1 * std::pow(0.80, 4), Vec3{0, 0.85, 0.9}},
        std::tuple{DoseRendering::Style::Colormap, 50.0, 0.1, Vec3{1, 0.9, 0}}}) {
    const Scene scene = doseSlab(gy);
    for (double step : {0.3, 1.0, 2.5}) {
      RenderSettings s = fixedSampling(step);
      s.ertAlpha = 1;
      s.shade = false;
      s.dose.style = style;
      s.dose.opacityPerMm = 0.1;
      const double alpha = 1 - std::exp(-sigma * 8);
      INFO("style " << toString(style) << ", " << gy << " Gy, step " << step);
      checkUniform(render(scene, orthoAlongZ(6), s, {6, 6}), alpha, rgb, 1e-4, 2e-4);
      checkUniform(renderReference(scene, orthoAlongZ(6), s, {6, 6}), alpha, rgb, 1e-6, 1e-6);
    }
  }
}

TEST_CASE("a dose transfer function of one's own reads the dose in % of the prescription", "[engine][fusion][analytic]") {
  // The slab of the test above, of 30 Gy. The function draws doses from 70 % of the prescription
  // at 0.3 opacity per mm, in one colour; given as JSON through the parameters, in percent and as
  // fractions ("relative").
  const Scene scene = doseSlab(30);
  const Vec3 rgb{0.2, 0.6, 1};
  for (const char* json : {R"({"colour": [[0, 0.2, 0.6, 1]], "opacity": [[70, 0], [70, 0.3]]})",
                           R"({"relative": true, "colour": [[0, 0.2, 0.6, 1]], "opacity": [[0.7, 0], [0.7, 0.3]]})"}) {
    FrameParameters p;
    applyParameters(ParameterSet::fromJson(std::string(R"({"doseStyle": "colormap", "doseTf": )") + json + "}",
                                           ParameterRequest::Params),
                    p);
    REQUIRE(p.settings.dose.transferFunction.opacityPoints().size() == 2);
    for (auto [rx, drawn] : {std::pair{40.0, true}, std::pair{42.5, true}, std::pair{45.0, false}}) {
      RenderSettings s = p.settings;
      s.dose.prescriptionGy = rx;  // 30 Gy is 75 %, 70.6 %, 66.7 % of it
      s.stepMm = 0.7;
      s.ertAlpha = 1;
      s.shade = false;
      const double alpha = drawn ? 1 - std::pow(0.7, 8) : 0;
      INFO(json << ", prescription " << rx);
      checkUniform(render(scene, orthoAlongZ(6), s, {6, 6}), alpha, rgb, 1e-4, 2e-4);
      checkUniform(renderReference(scene, orthoAlongZ(6), s, {6, 6}), alpha, rgb, 1e-6, 1e-6);
    }
  }
}

TEST_CASE("a dose drawn inside the body only is cut where the anatomy falls below the body value",
          "[engine][fusion][analytic]") {
  // A transparent CT box [−4, 4]³ mm, 0 for z < 0 and 1 above (its trilinear value crosses 0.5 at
  // z = 0), in a homogeneous 50 Gy dose: rays along z cross 4 mm of body, and at these steps
  // exactly 4 mm of samples lie in it.
  Volume ct = makeBox({8, 8, 8}, {1, 1, 1}, 0.0);
  ct.grid().originMm = {-3.5, -3.5, -3.5};
  for (std::int64_t k = 4; k < 8; ++k)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t i = 0; i < 8; ++i) ct.setValue(i, j, k, 1);
  Volume dose = makeBox({12, 12, 12}, {1, 1, 1}, 50.0);
  dose.grid().originMm = {-5.5, -5.5, -5.5};
  Scene scene = Scene::single(shared(ct), constantTf({1, 1, 1}, 0.0), "ct");
  scene.add({"dose", FieldKind::Dose, shared(std::move(dose)), {}});
  for (double step : {0.5, 1.0, 2.0}) {
    RenderSettings s = fixedSampling(step);
    s.ertAlpha = 1;
    s.shade = false;
    s.dose.style = DoseRendering::Style::Colormap;
    s.dose.opacityPerMm = 0.1;
    s.dose.insideBody = true;
    s.dose.bodyValue = 0.5;
    const Image img = render(scene, orthoAlongZ(6), s, {6, 6});
    const Image ref = renderReference(scene, orthoAlongZ(6), s, {6, 6});
    const double alpha = 1 - std::exp(-0.1 * 4);
    INFO("step " << step);
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) {
        CHECK(img.pixel(x, y)[3] == Approx(alpha).epsilon(1e-4));
        CHECK(ref.pixel(x, y)[3] == Approx(alpha).epsilon(2e-3));
      }
    RenderSettings whole = s;
    whole.dose.insideBody = false;
    CHECK(render(scene, orthoAlongZ(6), whole, {6, 6}).pixel(3, 3)[3] == Approx(1 - std::exp(-0.1 * 8)).epsilon(1e-4));
  }
}

TEST_CASE("the media of the fields add up in every sample", "[engine][fusion][analytic]") {
  // A blue CT medium and a red dose band over the same 8 mm: σ = σ_ct + σ_dose, and the colour is
  // the extinction-weighted mean.
  Volume ct = makeBox({8, 8, 8}, {1, 1, 1}, 1.0);
  ct.grid().originMm = {-3.5, -3.5, -3.5};
  Volume dose = makeBox({12, 12, 12}, {1, 1, 1}, 60.0);
  dose.grid().originMm = {-5.5, -5.5, -5.5};
  const double ctAlpha = 0.05;  // per mm
  const double sigmaCt = -std::log1p(-ctAlpha), sigmaDose = 0.1 * std::pow(1.07, 4);
  Scene scene = Scene::single(shared(ct), constantTf({0, 0, 1}, ctAlpha), "ct");
  scene.add({"dose", FieldKind::Dose, shared(dose), {}});
  RenderSettings s = fixedSampling(0.7);
  s.ertAlpha = 1;
  s.shade = false;
  s.dose.opacityPerMm = 0.1;
  const Image img = render(scene, orthoAlongZ(6), s, {4, 4});
  const Image ref = renderReference(scene, orthoAlongZ(6), s, {4, 4});
  const double sigma = sigmaCt + sigmaDose, alpha = 1 - std::exp(-sigma * 8);
  const Vec3 colour = (Vec3{0, 0, 1} * sigmaCt + Vec3{1, 0.1, 0.05} * sigmaDose) * (1 / sigma);
  for (const Image* im : {&img, &ref}) {
    const float* px = im->pixel(2, 2);
    CHECK(px[3] == Approx(alpha).epsilon(1e-4));
    for (int c = 0; c < 3; ++c) CHECK(px[c] == Approx(alpha * colour[c]).margin(2e-4));
  }
}

TEST_CASE("with a dose field, skipping stays exact and frames are the same on any threads, tiles and schedule",
          "[engine][fusion][invariance]") {
  const PlanScene& p = plan();
  const Camera camera = Camera::orbit(p.ct->grid(), 40, 15);
  const ImageSize size{46, 38};
  for (bool shade : {true, false}) {
    RenderSettings s = fixedSampling(1.2);
    s.shade = shade;
    s.threads = 1;
    const Image base = render(p.scene, camera, s, size);
    RenderSettings noSkip = s;
    noSkip.skipEmptySpace = false;
    CHECK(bitEqual(render(p.scene, camera, noSkip, size), base));
    RenderSettings wide = s;
    wide.threads = 2;
    wide.tileSize = 5;
    CHECK(bitEqual(render(p.scene, camera, wide, size), base));
    // Something of the dose shows: the image differs from the CT alone.
    const Scene alone = Scene::single(p.ct, p.scene.primary().transferFunction, "ct");
    CHECK_FALSE(bitEqual(render(alone, camera, s, size), base));
    Engine engine(p.scene, EngineOptions{2});
    for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
      INFO("shade " << shade << " scheduler " << int(sched));
      CHECK(bitEqual(progressiveFrame(engine, p.scene, camera, s, size, sched), base));
    }
  }
}

TEST_CASE("a fused frame agrees with the reference renderer", "[engine][fusion][reference]") {
  const PlanScene& p = plan();
  const Camera camera = Camera::orbit(p.ct->grid(), 40, 15);
  for (auto style : {DoseRendering::Style::Colormap, DoseRendering::Style::Isodose}) {
    RenderSettings s;  // the quality control chooses the step
    s.dose.prescriptionGy = 50;
    s.dose.opacityPerMm = 0.08;
    s.dose.style = style;
    const Image fast = render(p.scene, camera, s, {48, 48});
    const Image ref = renderReference(p.scene, camera, s, {48, 48});
    INFO("style " << toString(style));
    CHECK(compareImages(fast, ref).psnrDb >= 40);
  }
}

TEST_CASE("dose transfer functions: bands start at their levels, the colour map at its floor", "[engine][fusion]") {
  DoseRendering d;
  d.prescriptionGy = 60;
  d.opacityPerMm = 0.2;
  const TransferFunction bands = doseTransferFunction(d, 0);
  CHECK(bands.alpha(0.5 * 60 - 1e-6) == 0);
  for (double pct : kIsodoseLevelsPercent) {
    const double level = pct / 100 * 60;
    CHECK(bands.sigmaPerMm(level) == Approx(0.2 * std::pow(pct / 100, 4)));
    CHECK(bands.sigmaPerMm(level + 0.01) == Approx(0.2 * std::pow(pct / 100, 4)));
  }
  CHECK(bands.colour(61).x == 1.0);  // 100 %: yellow
  CHECK(bands.colour(59).z == 0.15);  // 95 %: green
  // Levels of one's own: bands from each, coloured by their percentage.
  DoseRendering own = d;
  own.levelsPercent = {30, 90};
  const TransferFunction two = doseTransferFunction(own, 0);
  CHECK(two.alpha(0.3 * 60 - 1e-6) == 0);
  CHECK(two.sigmaPerMm(0.3 * 60 + 1e-6) == Approx(0.2 * std::pow(0.3, 4)));
  CHECK(two.sigmaPerMm(0.9 * 60 + 1e-6) == Approx(0.2 * std::pow(0.9, 4)));
  CHECK(length(two.colour(55) - isodoseColour(90)) < 1e-9);
  CHECK(length(isodoseColour(30) - kIsodoseColours[0]) == 0);  // below the first default: its colour
  CHECK(length(isodoseColour(87.5) - (kIsodoseColours[1] * 0.5 + kIsodoseColours[2] * 0.5)) < 1e-12);
  d.style = DoseRendering::Style::Colormap;
  d.floorPercent = 20;
  const TransferFunction wash = doseTransferFunction(d, 0);
  CHECK(wash.alpha(12) == 0);
  CHECK(wash.sigmaPerMm(60) == Approx(0.2));
  CHECK(wash.sigmaPerMm(90) == Approx(0.2));
  CHECK(wash.sigmaPerMm(36) == Approx(0.2 * 0.5).epsilon(0.05));  // alpha is linear between the points
  // The other colour maps: the same opacity, their own colours.
  d.colourMap = "hot";
  const TransferFunction hot = doseTransferFunction(d, 0);
  CHECK(hot.opacityPoints().size() == wash.opacityPoints().size());
  CHECK(hot.sigmaPerMm(36) == wash.sigmaPerMm(36));
  CHECK(length(hot.colour(66) - Vec3{1, 1, 0.85}) < 1e-12);  // 110 %: white
  CHECK(length(hot.colour(12) - Vec3{0.35, 0, 0}) < 1e-12);  // the floor: dark red
  d.colourMap = "red";
  CHECK(length(doseTransferFunction(d, 0).colour(40) - doseTransferFunction(d, 0).colour(70)) == 0);
  // A function of one's own, in % of the prescription, in place of all that.
  d.transferFunction = TransferFunction({{50, {0, 1, 0}}, {100, {1, 0, 1}}}, {{80, 0.0}, {120, 0.5}}, 2.0);
  const TransferFunction mine = doseTransferFunction(d, 0);
  CHECK(mine.unitLengthMm() == 2.0);
  CHECK(mine.alpha(0.8 * 60) == 0);
  CHECK(mine.alpha(1.2 * 60) == Approx(0.5));
  CHECK(mine.alpha(60) == Approx(0.25));
  CHECK(length(mine.colour(45) - Vec3{0.5, 0.5, 0.5}) < 1e-12);  // 75 %: halfway
  d.transferFunction = {};
  d.colourMap = "wash";
  d.prescriptionGy = 0;
  CHECK(doseTransferFunction(d, 70).sigmaPerMm(70) == Approx(0.2));  // the field's maximum stands in
  CHECK_THROWS_WITH(doseTransferFunction(d, 0), Catch::Contains("prescription"));
}

TEST_CASE("the built-in plan gives 60 Gy at its isocentre, nothing outside the head, on a grid of its own",
          "[engine][fusion][phantom]") {
  const Volume head = makeSheppLogan(64);
  const Volume dose = makeHeadDose(64);
  const Grid& g = dose.grid();
  CHECK(g.hasPatientSpace);
  CHECK(g.spacingMm.x == Approx(1.3 * head.grid().spacingMm.x));
  // Its own lattice: centred on the head, then moved by 0.37 of a dose voxel on every axis.
  const Vec3 c = g.voxelFromWorld(head.grid().centreMm());
  for (int a = 0; a < 3; ++a) CHECK(c[a] == Approx(0.5 * double(g.dims[std::size_t(a)] - 1) - 0.37).margin(1e-9));
  const Vec3 iso = g.voxelFromWorld({25, -15, 20});
  CHECK(trilinear(dose, iso) == Approx(60).epsilon(0.03));  // the voxels around it, not the point itself
  CHECK(dose.range().hi == Approx(60).epsilon(0.1));
  // No dose outside the head's outer ellipsoid (69 × 92 × 81 mm semi-axes); the head itself is air there.
  std::mt19937 rng(3);
  int outside = 0;
  for (int n = 0; n < 2000; ++n) {
    const std::int64_t i = rng() % g.dims[0], j = rng() % g.dims[1], k = rng() % g.dims[2];
    const Vec3 p = g.worldFromVoxel({double(i), double(j), double(k)});
    const Vec3 q{p.x / 69, p.y / 92, p.z / 81};
    if (dot(q, q) <= 1) continue;
    ++outside;
    CHECK(dose.value(i, j, k) == 0);
    if (dot(q, q) > 1.2) CHECK(trilinear(head, head.grid().voxelFromWorld(p)) < -900);  // clear of the blurred edge
  }
  CHECK(outside > 200);
  // Seven beams cross at the isocentre: 50 mm from it in the beams' plane only some of them pass,
  // and 50 mm above it, beyond the field's 23 mm half height, none does.
  const double inPlane = trilinear(dose, g.voxelFromWorld({25 - 50, -15, 20}));
  CHECK(inPlane < 0.75 * 60);
  CHECK(inPlane > 0.05 * 60);
  CHECK(trilinear(dose, g.voxelFromWorld({25, -15, 20 + 50})) < 0.01 * 60);
  CHECK_THROWS_AS(makeHeadDose(64, 0), std::invalid_argument);
}

TEST_CASE("a dose-only MIP along a voxel axis is the largest dose voxel of each column", "[engine][fusion][analytic]") {
  // Orthographic rays along +z through the voxel centres of a centred grid (equal x and y spacing):
  // pixel (px, py) meets the column i = n_x − 1 − px, j = n_y − 1 − py (screen right is world −x, row
  // 0 is +y). At a step of one z spacing the samples are the column's voxel centres, so the MIP is
  // the column's largest voxel.
  Grid g;
  g.dims = {24, 20, 16};
  g.spacingMm = {2.5, 2.5, 3.0};
  g.originMm = {-0.5 * 23 * 2.5, -0.5 * 19 * 2.5, -0.5 * 15 * 3.0};
  g.hasPatientSpace = true;
  const auto dose = shared(randomDose(g, 5));
  Scene scene;
  scene.add({"dose", FieldKind::Dose, dose, {}});
  RenderSettings s;
  s.mode = BlendMode::Mip;
  s.stepMm = 3.0;
  s.window = {0, 70};
  const Image mip = render(scene, orthoAlongZ(20 * 2.5), s, {24, 20});
  for (int py = 0; py < 20; ++py)
    for (int px = 0; px < 24; ++px) {
      double best = -1;
      for (std::int64_t k = 0; k < 16; ++k) best = std::max(best, dose->value(23 - px, 19 - py, k));
      INFO("pixel " << px << ", " << py);
      CHECK(mip.valueAt(px, py) == Approx(best).epsilon(1e-5));
    }
}
