// Scenes of named fields, the settings every renderer resolves them with, and the engine's rule
// that a request draws only the engine's own fields.
#include <catch2/catch.hpp>

#include <cmath>

#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

std::shared_ptr<const Volume> sphere() {
  static const auto v = std::make_shared<const Volume>(makePhantom("sphere", 16));
  return v;
}

}  // namespace

TEST_CASE("a scene keeps its fields in order, by unique name, each with a volume", "[engine][scene]") {
  Scene scene = Scene::single(sphere(), constantTf({1, 1, 1}, 0.1), "ct");
  CHECK(scene.size() == 1);
  CHECK(scene.primary().name == "ct");
  CHECK(scene.primary().kind == FieldKind::Scalar);
  scene.add({"dose", FieldKind::Dose, sphere(), {}});
  CHECK(scene.size() == 2);
  CHECK(scene.fields()[1].name == "dose");
  REQUIRE(scene.find("dose") != nullptr);
  CHECK(scene.find("dose")->kind == FieldKind::Dose);
  CHECK(scene.find("labels") == nullptr);
  CHECK_THROWS_WITH(scene.add({"dose", FieldKind::Dose, sphere(), {}}), Catch::Contains("already") && Catch::Contains("dose"));
  CHECK_THROWS_WITH(scene.add({"", FieldKind::Scalar, sphere(), {}}), Catch::Contains("name"));
  CHECK_THROWS_WITH(scene.add({"empty", FieldKind::Scalar, nullptr, {}}), Catch::Contains("empty"));
  CHECK_THROWS_WITH(scene.add({"void", FieldKind::Scalar, std::make_shared<const Volume>(), {}}), Catch::Contains("void"));
  CHECK(scene.remove("dose"));
  CHECK_FALSE(scene.remove("dose"));
  CHECK(scene.size() == 1);
  scene.validate();
  scene.fields()[0].name.clear();
  CHECK_THROWS_AS(scene.validate(), std::invalid_argument);
  CHECK_THROWS_WITH(Scene().validate(), Catch::Contains("no field"));
  CHECK(parseFieldKind(toString(FieldKind::Labels)) == FieldKind::Labels);
  CHECK_THROWS_WITH(parseFieldKind("mask"), Catch::Contains("scalar, dose, labels"));
}

TEST_CASE("resolveSettings makes every default concrete from the primary field and checks the rest",
          "[engine][scene][settings]") {
  const Volume box = makeBox({10, 12, 8}, {0.8, 0.5, 2.0}, 7.0);
  const Scene scene = sceneOf(box, constantTf({1, 1, 1}, 0.1));
  const RenderSettings r = resolveSettings(RenderSettings{}, scene, {16, 16});
  CHECK(r.stepMm == 0);  // under a quality target the frame chooses the step and early termination
  CHECK(std::isnan(r.ertAlpha));
  RenderSettings fixed;
  fixed.qualityDb = 0;
  const RenderSettings f = resolveSettings(fixed, scene, {16, 16});
  CHECK(f.stepMm == 0.25);  // without one: half the smallest spacing, and 0.99
  CHECK(f.ertAlpha == 0.99);
  CHECK(r.window.lo == box.range().lo);
  CHECK(r.window.hi == box.range().hi);
  CHECK(r.muZeroValue == box.range().lo);
  RenderSettings given;
  given.stepMm = 0.7;
  given.window = {1, 5};
  given.muZeroValue = 2;
  const RenderSettings kept = resolveSettings(given, scene, {16, 16});
  CHECK(kept.stepMm == 0.7);
  CHECK(kept.window.lo == 1);
  CHECK(kept.window.hi == 5);
  CHECK(kept.muZeroValue == 2);
  // Resolving twice changes nothing: what the renderers take as given is a fixed point.
  const RenderSettings twice = resolveSettings(f, scene, {16, 16});
  CHECK(twice.stepMm == f.stepMm);
  CHECK(twice.window.lo == f.window.lo);
  for (double bad : {-1.0, 10.0, 100.0, double(NAN)}) {
    RenderSettings q;
    q.qualityDb = bad;
    CHECK_THROWS_WITH(resolveSettings(q, scene, {16, 16}), Catch::Contains("quality"));
  }

  CHECK_THROWS_WITH(resolveSettings({}, sceneOf(box), {16, 16}), Catch::Contains("transfer function") && Catch::Contains("volume"));
  RenderSettings mip;
  mip.mode = BlendMode::Mip;
  CHECK_NOTHROW(resolveSettings(mip, sceneOf(box), {16, 16}));  // MIP needs no transfer function
  CHECK_THROWS_WITH(resolveSettings({}, Scene(), {16, 16}), Catch::Contains("no field"));
  // A second field is drawn in composite mode, point-sampled; elsewhere it is refused by name.
  Scene two = scene;
  two.add({"dose", FieldKind::Dose, sphere(), {}});
  CHECK_NOTHROW(resolveSettings({}, two, {16, 16}));
  CHECK_THROWS_WITH(resolveSettings(mip, two, {16, 16}), Catch::Contains("mode") && Catch::Contains("'dose'"));
  RenderSettings preint;
  preint.preIntegrate = true;
  CHECK_THROWS_WITH(resolveSettings(preint, two, {16, 16}), Catch::Contains("preintegrate") && Catch::Contains("'dose'"));
  Scene labelled = scene;
  labelled.add({"structures", FieldKind::Labels, sphere(), {}});
  CHECK_THROWS_WITH(resolveSettings({}, labelled, {16, 16}), Catch::Contains("'structures'"));
  Scene untyped = scene;
  untyped.add({"mr", FieldKind::Scalar, sphere(), {}});
  CHECK_THROWS_WITH(resolveSettings({}, untyped, {16, 16}), Catch::Contains("transfer function") && Catch::Contains("'mr'"));
  Scene noDose = scene;
  noDose.add({"dose", FieldKind::Dose, std::make_shared<const Volume>(makeBox({4, 4, 4}, {1, 1, 1}, 0.0)), {}});
  CHECK_THROWS_WITH(resolveSettings({}, noDose, {16, 16}), Catch::Contains("prescription") && Catch::Contains("'dose'"));
  RenderSettings rx;
  rx.dose.prescriptionGy = 60;
  CHECK_NOTHROW(resolveSettings(rx, noDose, {16, 16}));
  for (double bad : {-1.0, double(NAN), double(INFINITY)}) {
    RenderSettings d;
    d.dose.prescriptionGy = bad;
    CHECK_THROWS_WITH(resolveSettings(d, two, {16, 16}), Catch::Contains("prescription"));
    d = {};
    d.dose.opacityPerMm = bad;
    CHECK_THROWS_WITH(resolveSettings(d, two, {16, 16}), Catch::Contains("doseOpacity"));
    d = {};
    d.dose.floorPercent = bad;
    CHECK_THROWS_WITH(resolveSettings(d, two, {16, 16}), Catch::Contains("doseFloor"));
  }
  // Isodose levels: the range the parameter table gives the CLI, the protocol and sessions.
  for (double level : {1.0, 1000.0}) {
    RenderSettings d;
    d.dose.levelsPercent = {level};
    CHECK_NOTHROW(resolveSettings(d, two, {16, 16}));
  }
  for (double bad : {0.5, 1000.5, -5.0, double(NAN)}) {
    RenderSettings d;
    d.dose.levelsPercent = {bad};
    CHECK_THROWS_WITH(resolveSettings(d, two, {16, 16}), Catch::Contains("isodose") && Catch::Contains("1..1000"));
  }
}

TEST_CASE("an engine renders its own fields only, with whatever transfer function a request brings",
          "[engine][scene]") {
  const Scene scene = Scene::single(sphere(), constantTf({1, 1, 1}, 0.1), "ct");
  Engine engine(scene, EngineOptions{1});
  CHECK(engine.scene().primary().volume == sphere());
  FrameRequest r;
  r.camera = Camera::orbit(sphere()->grid(), 0, 0);
  r.size = {16, 16};
  r.refinement = Refinement::fromLevels(2);
  r.settings.shade = false;  // a white specular highlight would hide the colour
  r.scene = scene;
  r.scene.primary().transferFunction = constantTf({1, 0, 0}, 0.5);  // another look: fine
  auto sink = std::make_shared<ImageAssembler>(r.size, r.refinement);
  RenderHandle h = engine.render(r, sink);
  h.wait();
  CHECK(sink->image().pixel(8, 8)[1] == 0.f);  // red: the request's function was used
  CHECK(sink->image().pixel(8, 8)[0] > 0.f);

  FrameRequest other = r;
  other.scene = Scene::single(std::make_shared<const Volume>(*sphere()), constantTf({1, 1, 1}, 0.1), "ct");
  CHECK_THROWS_WITH(engine.render(other, sink), Catch::Contains("another volume"));
  other.scene = Scene::single(sphere(), constantTf({1, 1, 1}, 0.1), "mri");
  CHECK_THROWS_WITH(engine.render(other, sink), Catch::Contains("'mri'"));
  other.scene = Scene();
  CHECK_THROWS_WITH(engine.render(other, sink), Catch::Contains("no field"));
  CHECK_THROWS_AS(Engine(Scene()), std::invalid_argument);
}
