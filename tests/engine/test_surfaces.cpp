// Surfaces over the anatomy: isodose surfaces of a dose field (DoseRendering::Style::Surfaces)
// and structures (FieldKind::Structure), each a translucent shell where its field crosses a value.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "render_test_util.hpp"
#include "tilecast/dvh.hpp"
#include "tilecast/engine.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

// An anatomy that adds nothing: 48³ voxels of 1 mm centred at 0, transparent everywhere.
Scene emptyAnatomy() {
  Volume v = makeBox({48, 48, 48}, {1, 1, 1}, 0.0);
  v.grid().hasPatientSpace = true;
  return Scene::single(shared(std::move(v)), constantTf({1, 1, 1}, 0.0), "ct");
}

// d(r) = 60 (1 − r / 30) Gy about the origin, on a rotated 1.5 mm grid offset by a fraction of a
// voxel from the anatomy's.
Volume radialDose() {
  Grid g;
  g.dims = {41, 41, 41};
  g.spacingMm = {1.5, 1.5, 1.5};
  g.direction = rotation({1, 2, 3}, 20);
  g.hasPatientSpace = true;
  g.originMm = -(g.worldFromVoxelLinear() * Vec3{20.37, 19.81, 20.12});
  Volume dose(g, VoxelType::F32);
  for (std::int64_t k = 0; k < 41; ++k)
    for (std::int64_t j = 0; j < 41; ++j)
      for (std::int64_t i = 0; i < 41; ++i)
        dose.setValue(i, j, k, std::max(0.0, 60 * (1 - length(g.worldFromVoxel({double(i), double(j), double(k)})) / 30)));
  return dose;
}

// What a ray through concentric translucent shells of these radii gathers at distance rho from
// their centre: the front faces outside in, then the back faces inside out.
Vec3 throughShells(const std::vector<std::pair<double, Vec3>>& shells, double rho, double alpha) {
  std::vector<Vec3> crossed;
  for (const auto& [radius, colour] : shells)  // outermost first
    if (radius > rho) crossed.push_back(colour);
  std::vector<Vec3> order = crossed;
  order.insert(order.end(), crossed.rbegin(), crossed.rend());
  Vec3 out{};
  double tr = 1;
  for (const Vec3& c : order) out = out + c * (tr * alpha), tr *= 1 - alpha;
  return out;
}

}  // namespace

TEST_CASE("isodose surfaces of a radial dose are nested spheres, each crossed twice as a translucent shell",
          "[engine][surfaces][analytic]") {
  Scene scene = emptyAnatomy();
  scene.add({"dose", FieldKind::Dose, shared(radialDose()), {}});
  RenderSettings s;
  s.shade = false;
  s.dose.style = DoseRendering::Style::Surfaces;
  s.dose.prescriptionGy = 40;
  s.dose.surfaceOpacity = 0.25;
  // Levels of 50, 80, 95, 100 and 107 % of 40 Gy: spheres of radius 30 (1 − L / 60).
  std::vector<std::pair<double, Vec3>> shells;
  for (int i = 0; i < 5; ++i)
    shells.push_back({30 * (1 - kIsodoseLevelsPercent[i] / 100 * 40 / 60), kIsodoseColours[i]});
  const double height = 48;
  const int size = 129;
  for (double step : {0.3, 1.7, -1.0}) {
    if (step < 0) {  // levels of the user's: 40 and 75 %, in colours between the defaults'
      s.dose.levelsPercent = {40, 75};
      shells = {{30 * (1 - 0.40 * 40 / 60), isodoseColour(40)}, {30 * (1 - 0.75 * 40 / 60), isodoseColour(75)}};
      step = 0.9;
    }
    s.stepMm = step;
    s.ertAlpha = 1;
    const Image img = render(scene, orthoAlongZ(height), s, {size, size});
    int checked = 0;
    for (int py = 0; py < size; ++py)
      for (int px = 0; px < size; ++px) {
        const Vec3 p = orthoPixelPoint(px, py, size, size, height);
        const double rho = std::hypot(p.x, p.y);
        // Away from the silhouettes, where a pixel's ray grazes a shell.
        if (std::any_of(shells.begin(), shells.end(), [&](const auto& sh) { return std::abs(sh.first - rho) < 0.4; }))
          continue;
        const Vec3 want = throughShells(shells, rho, 0.25);
        INFO("step " << step << " pixel " << px << "," << py << " rho " << rho);
        REQUIRE(img.pixel(px, py)[0] == Approx(want.x).margin(2e-5));
        REQUIRE(img.pixel(px, py)[1] == Approx(want.y).margin(2e-5));
        REQUIRE(img.pixel(px, py)[2] == Approx(want.z).margin(2e-5));
        ++checked;
      }
    CHECK(checked > size * size / 2);
  }
}

TEST_CASE("a structure is drawn where its smoothed mask crosses one half, in its colour",
          "[engine][surfaces][analytic]") {
  // A ball of radius 9.5 voxels (1 mm) as the 1s of a label volume, a second label beside it.
  Grid g;
  g.dims = {40, 40, 40};
  g.spacingMm = {1, 1, 1};
  g.originMm = {-19.5, -19.5, -19.5};
  g.hasPatientSpace = true;
  Volume labels(g, VoxelType::U8);
  for (std::int64_t k = 0; k < 40; ++k)
    for (std::int64_t j = 0; j < 40; ++j)
      for (std::int64_t i = 0; i < 40; ++i) {
        const Vec3 w = g.worldFromVoxel({double(i), double(j), double(k)});
        if (length(w) < 9.5) labels.setValue(i, j, k, 1);
        if (length(w - Vec3{15, 15, 15}) < 2) labels.setValue(i, j, k, 3);
      }
  labels.updateRange();
  StructureMasks masks;
  masks.encoding = StructureEncoding::Labels;
  masks.names = {"ball"};
  const std::vector<Field> fields = structureFields(labels, masks);
  REQUIRE(fields.size() == 2);  // label 2 has no voxel
  CHECK(fields[0].name == "ball");
  CHECK(fields[1].name == "label 3");
  CHECK(fields[0].kind == FieldKind::Structure);
  CHECK(length(fields[0].colour - fields[1].colour) > 0.1);
  // Each on the sub-grid of its voxels and two voxels of margin, placed where its voxels are.
  const Grid& ball = fields[0].volume->grid();
  // Voxel centres sit at half-millimetres: the ball's are −8.5 … 8.5 on each axis (18 of them).
  CHECK(ball.dims[0] == 18 + 4);
  const Vec3 centre = ball.worldFromVoxel({0.5 * double(ball.dims[0] - 1), 0.5 * double(ball.dims[1] - 1),
                                           0.5 * double(ball.dims[2] - 1)});
  CHECK(length(centre) < 1e-9);
  CHECK(fields[1].volume->grid().dims[0] == 4 + 4);  // 13.5 … 16.5
  CHECK(fields[0].volume->value(0, 11, 11) == 0.0);  // the margin is outside
  CHECK(fields[0].volume->value(11, 11, 11) == 1.0);  // deep inside

  Scene scene = emptyAnatomy();
  scene.add(fields[0]);
  RenderSettings s;
  s.shade = false;
  s.dose.surfaceOpacity = 0.4;
  s.stepMm = 0.7;
  s.ertAlpha = 1;
  const double height = 48;
  const int size = 97;
  const Image img = render(scene, orthoAlongZ(height), s, {size, size});
  const Vec3 c = fields[0].colour;
  const double twice = 0.4 * (2 - 0.4);
  int inside = 0, outside = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      const Vec3 p = orthoPixelPoint(px, py, size, size, height);
      const double rho = std::hypot(p.x, p.y);
      INFO("pixel " << px << "," << py << " rho " << rho);
      if (rho < 8) {
        ++inside;
        REQUIRE(img.pixel(px, py)[0] == Approx(c.x * twice).margin(2e-5));
        REQUIRE(img.pixel(px, py)[2] == Approx(c.z * twice).margin(2e-5));
      } else if (rho > 11) {
        ++outside;
        REQUIRE(img.pixel(px, py)[3] == 0.f);
      }
    }
  CHECK(inside > 500);
  CHECK(outside > 3000);
}

TEST_CASE("a structure's outline is opaque where the ray grazes it and gone where it faces the ray",
          "[engine][surfaces][analytic]") {
  // A structure whose value falls linearly through 0.5 at r = 15 mm: a sphere. Orthographic rays
  // along z at distance rho from its centre cross it twice, where the normal makes
  // cos θ = sqrt(1 − (rho / 15)²) with the ray; each crossing is an outline of opacity
  // outlineOpacity(cos θ), unshaded. The view is 3.6 mm wide about x = 13.6 mm, the rim and inside it, and the
  // structure's grid (of 0.25 mm, so that trilinear interpolation moves the sphere by under 1 µm)
  // covers what its rays cross of it.
  Grid g;
  g.dims = {21, 25, 97};
  g.spacingMm = {0.25, 0.25, 0.25};
  g.originMm = {11.5, -3, -12};
  g.hasPatientSpace = true;
  Volume ball(g, VoxelType::F32);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const double r = length(g.worldFromVoxel({double(i), double(j), double(k)}));
        ball.setValue(i, j, k, std::clamp(0.5 + (15 - r) / 4, 0.0, 1.0));
      }
  ball.updateRange();
  Scene scene = emptyAnatomy();
  Field structure{"ball", FieldKind::Structure, shared(std::move(ball)), {}};
  structure.colour = {1, 0.5, 0.25};
  scene.add(structure);
  RenderSettings s;
  s.dose.structureStyle = DoseRendering::StructureStyle::Outlines;
  s.stepMm = 0.25;
  s.ertAlpha = 1;
  const double x0 = 13.6, height = 3.6;
  Camera camera = Camera::lookAtCamera({x0, 0, -200}, {x0, 0, 0}, {0, 1, 0}, Projection::Orthographic);
  camera.orthoHeightMm = height;
  const int size = 97;
  s.shade = false;
  const Image img = render(scene, camera, s, {size, size});
  s.shade = true;
  CHECK(bitEqual(render(scene, camera, s, {size, size}), img));  // outlines are not shaded
  int rim = 0, facing = 0;
  for (int py = 0; py < size; ++py)
    for (int px = 0; px < size; ++px) {
      const Vec3 p = orthoPixelPoint(px, py, size, size, height);
      const double rho = std::hypot(x0 + p.x, p.y);
      INFO("pixel " << px << "," << py << " rho " << rho);
      const float* got = img.pixel(px, py);
      if (rho > 15.01) {
        REQUIRE(got[3] == 0.f);
        continue;
      }
      if (rho > 14.99) continue;  // within the interpolation's reach of the rim
      const double cosine = std::sqrt(1 - rho * rho / 225);
      // Where the chord is shorter than a step or two the crossings may fall between samples.
      if (2 * 15 * cosine < 2 * s.stepMm) continue;
      const double a = outlineOpacity(cosine), both = a + (1 - a) * a;
      if (a == 0) {
        if (cosine > kOutlineCosine + 0.01) {
          ++facing;
          REQUIRE(got[3] == 0.f);
        }
        continue;
      }
      ++rim;
      REQUIRE(got[3] == Approx(both).margin(0.01));
      REQUIRE(got[0] == Approx(both * 1).margin(0.01));
      REQUIRE(got[1] == Approx(both * 0.5).margin(0.01));
      REQUIRE(got[2] == Approx(both * 0.25).margin(0.01));
    }
  CHECK(rim > 1000);
  CHECK(facing > 1000);
}

TEST_CASE("with surfaces, skipping stays exact and frames are the same on any threads, tiles and schedule",
          "[engine][surfaces][invariance]") {
  auto ct = std::make_shared<const Volume>(makeSheppLogan(64));  // voxels of 3.125 mm
  Scene scene = Scene::single(ct, presetTransferFunction("ct-bone", ct->range(), guessHuOffset(*ct)), "ct");
  scene.add({"dose", FieldKind::Dose, shared(makeHeadDose(64)), {}});  // seven beams, on a grid of its own
  // A structure on its own rotated grid: a block of 1s.
  Grid g;
  g.dims = {9, 7, 8};
  g.spacingMm = {2, 2.5, 3};
  g.direction = rotation({0, 1, 1}, 35);
  g.originMm = ct->grid().centreMm() - Vec3{12, 3, 4};
  Volume block(g, VoxelType::U8);
  for (std::int64_t k = 2; k < 6; ++k)
    for (std::int64_t j = 2; j < 5; ++j)
      for (std::int64_t i = 2; i < 7; ++i) block.setValue(i, j, k, 1);
  block.updateRange();
  StructureMasks masks;
  for (Field& f : structureFields(block, masks)) scene.add(std::move(f));
  REQUIRE(scene.size() == 3);
  const Camera camera = Camera::orbit(ct->grid(), 40, 15);
  const ImageSize size{46, 38};
  // A fine step, and one of about four voxels of the CT: a crossing's next sample may then lie
  // cells away (of 2 voxels, below), and the sample before it in a skipped cell.
  for (auto [shade, step, outlines] : {std::tuple{true, 1.3, false}, std::tuple{false, 1.3, false},
                                       std::tuple{true, 12.0, false}, std::tuple{false, 20.0, false},
                                       std::tuple{true, 1.3, true}, std::tuple{false, 12.0, true}}) {
    RenderSettings s;
    s.shade = shade;
    s.stepMm = step;
    s.ertAlpha = 0.99;
    s.dose.style = DoseRendering::Style::Surfaces;
    if (outlines) s.dose.structureStyle = DoseRendering::StructureStyle::Outlines;
    s.threads = 1;
    const Image base = render(scene, camera, s, size);
    const Scene alone = Scene::single(ct, scene.primary().transferFunction, "ct");
    INFO("shade " << shade << " step " << step << " outlines " << outlines);
    CHECK_FALSE(bitEqual(render(alone, camera, s, size), base));  // the surfaces show
    RenderSettings noSkip = s;
    noSkip.skipEmptySpace = false;
    CHECK(bitEqual(render(scene, camera, noSkip, size), base));
    RenderSettings wide = s;
    wide.threads = 2;
    wide.tileSize = 5;
    CHECK(bitEqual(render(scene, camera, wide, size), base));
    for (int cell : {2, 16}) {  // cells smaller than a step, and larger
      RenderSettings cells = s, cellsNoSkip = s;
      cells.macrocellSize = cell;
      cellsNoSkip.skipEmptySpace = false;
      INFO("macrocell " << cell);
      CHECK(bitEqual(render(scene, camera, cells, size), render(scene, camera, cellsNoSkip, size)));
    }
    Engine engine(scene, EngineOptions{2});
    for (Scheduler sched : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels}) {
      INFO("scheduler " << int(sched));
      CHECK(bitEqual(progressiveFrame(engine, scene, camera, s, size, sched), base));
    }
  }
}

TEST_CASE("surfaces at the quality target agree with the reference renderer", "[engine][surfaces][reference]") {
  auto ct = std::make_shared<const Volume>(makeSheppLogan(32));
  Scene scene = Scene::single(ct, presetTransferFunction("ct-glass", ct->range(), guessHuOffset(*ct)), "ct");
  Volume dose = radialDose();
  dose.grid().originMm = dose.grid().originMm + ct->grid().centreMm();
  scene.add({"dose", FieldKind::Dose, shared(std::move(dose)), {}});
  const Camera camera = Camera::orbit(ct->grid(), 30, 20);
  RenderSettings s;  // the quality control chooses the step
  s.dose.style = DoseRendering::Style::Surfaces;
  s.dose.prescriptionGy = 40;
  const Image fast = render(scene, camera, s, {48, 48});
  const Image ref = renderReference(scene, camera, s, {48, 48});
  CHECK(compareImages(fast, ref).psnrDb >= 40);
  // A structure outlined: a ball of 40 mm on a rotated grid of its own.
  Grid g;
  g.dims = {36, 36, 36};
  g.spacingMm = {2.5, 2.5, 2.5};
  g.direction = rotation({0, 1, 1}, 35);
  g.originMm = ct->grid().centreMm() - g.worldFromVoxelLinear() * Vec3{17.3, 17.6, 17.5};
  Volume ball(g, VoxelType::U8);
  for (std::int64_t k = 0; k < 36; ++k)
    for (std::int64_t j = 0; j < 36; ++j)
      for (std::int64_t i = 0; i < 36; ++i)
        if (length(g.worldFromVoxel({double(i), double(j), double(k)}) - ct->grid().centreMm()) < 40)
          ball.setValue(i, j, k, 1);
  ball.updateRange();
  for (Field& f : structureFields(ball, StructureMasks{})) scene.add(std::move(f));
  s.dose.structureStyle = DoseRendering::StructureStyle::Outlines;
  const Image outlined = render(scene, camera, s, {48, 48});
  CHECK_FALSE(bitEqual(outlined, fast));
  CHECK(compareImages(outlined, renderReference(scene, camera, s, {48, 48})).psnrDb >= 40);
}

TEST_CASE("a surface opacity without a surface to draw, and packed labels, are refused by name",
          "[engine][surfaces]") {
  auto ct = std::make_shared<const Volume>(makeSheppLogan(16));
  FrameParameters p;
  applyParameters(ParameterSet::fromJson(R"({"surfaceOpacity": 0.6})", ParameterRequest::Params), p);
  const Scene alone = Scene::single(ct, {}, "ct");
  CHECK_THROWS_WITH(makeFrameRequest(p, alone), Catch::StartsWith("surfaceOpacity: has no meaning"));
  Scene withDose = alone;
  withDose.add({"dose", FieldKind::Dose, ct, {}});
  CHECK_THROWS_WITH(makeFrameRequest(p, withDose), Catch::StartsWith("surfaceOpacity: has no meaning"));
  applyParameters(ParameterSet::fromJson(R"({"doseStyle": "surfaces"})", ParameterRequest::Params), p);
  CHECK_NOTHROW(makeFrameRequest(p, withDose));
  // Structures drawn as outlines only: no surface opacity to speak of; a structure style needs a structure.
  FrameParameters outlines;
  applyParameters(ParameterSet::fromJson(R"({"structureStyle": "outlines"})", ParameterRequest::Params), outlines);
  CHECK_THROWS_WITH(makeFrameRequest(outlines, alone), Catch::StartsWith("structureStyle: has no meaning"));
  Scene withStructure = alone;
  withStructure.add({"s", FieldKind::Structure, ct, {}});
  CHECK_NOTHROW(makeFrameRequest(outlines, withStructure));
  applyParameters(ParameterSet::fromJson(R"({"surfaceOpacity": 0.5})", ParameterRequest::Params), outlines);
  CHECK_THROWS_WITH(makeFrameRequest(outlines, withStructure), Catch::StartsWith("surfaceOpacity: has no meaning"));
  // Only what a request gives is checked: an opacity set for surfaces stays in a server's state,
  // unused, when a later request draws the structures as outlines; and so do dose settings after
  // the dose's style changes.
  FrameParameters server;
  applyParameters(ParameterSet::fromJson(R"({"surfaceOpacity": 0.6})", ParameterRequest::Params), server);
  CHECK_NOTHROW(makeFrameRequest(server, withStructure));
  applyParameters(ParameterSet::fromJson(R"({"structureStyle": "outlines"})", ParameterRequest::Params), server);
  CHECK_NOTHROW(makeFrameRequest(server, withStructure));
  CHECK(server.settings.dose.surfaceOpacity == 0.6);
  applyParameters(ParameterSet::fromJson(R"({"azimuth": 20})", ParameterRequest::Camera), server);
  CHECK_NOTHROW(makeFrameRequest(server, withStructure));
  applyParameters(ParameterSet::fromJson(R"({"surfaceOpacity": 0.4})", ParameterRequest::Params), server);
  CHECK_THROWS_WITH(makeFrameRequest(server, withStructure), Catch::StartsWith("surfaceOpacity: has no meaning"));
  // A dose parameter on a scene without a dose is refused by name, at its default value too.
  FrameParameters plain;
  applyParameters(ParameterSet::fromJson(R"({"doseInBody": false})", ParameterRequest::Params), plain);
  CHECK_THROWS_WITH(makeFrameRequest(plain, alone), Catch::StartsWith("doseInBody: has no meaning"));
  CHECK_NOTHROW(makeFrameRequest(plain, withDose));
  CHECK_THROWS_WITH(applyParameters(ParameterSet::fromJson(R"({"structureStyle": "lines"})", ParameterRequest::Params),
                                    outlines),
                    Catch::Contains("surfaces,outlines"));
  Scene withLabels = Scene::single(ct, defaultTransferFunction(*ct), "ct");
  withLabels.add({"labels", FieldKind::Labels, ct, {}});
  CHECK_THROWS_WITH(render(withLabels, Camera::orbit(ct->grid(), 0, 0), RenderSettings{}, {8, 8}),
                    Catch::Contains("field of kind structure"));
}
