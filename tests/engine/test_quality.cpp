// Error-controlled sampling: the step and early termination chosen for a quality target meet it
// against the reference, depend on the data and the look but not on the camera or thread count.
#include <catch2/catch.hpp>

#include <cmath>

#include <tbb/task_arena.h>

#include "render_test_util.hpp"

using namespace tilecast;
using namespace tilecast::test;

namespace {

std::shared_ptr<const Volume> head() {
  static const auto v = std::make_shared<const Volume>(makeSheppLogan(64));
  return v;
}

Scene sceneWith(const std::string& preset) {
  return Scene::single(head(), presetTransferFunction(preset, head()->range(), guessHuOffset(*head())));
}

double psnrAgainstReference(const Scene& scene, const RenderSettings& s, ImageSize size, const Camera& cam) {
  return compareImages(render(scene, cam, s, size), renderReference(scene, cam, s, size)).psnrDb;
}

}  // namespace

TEST_CASE("the sampling chosen for a target meets it against the reference", "[engine][quality]") {
  const Camera cam = Camera::orbit(head()->grid(), 30, 20, 1.3);
  for (const char* preset : {"ct-bone", "ct-skin", "ct-glass"})
    for (double target : {35.0, 45.0}) {
      const Scene scene = sceneWith(preset);
      RenderSettings s;
      s.qualityDb = target;
      const SamplingChoice c = chooseSampling(scene, s);
      const double measured = psnrAgainstReference(scene, s, {64, 64}, cam);
      INFO(preset << " at " << target << " dB: step " << c.stepMm << " mm, ert " << c.ertAlpha << ", predicted "
                  << c.predictedPsnrDb << " dB, measured " << measured << " dB");
      CHECK(c.chosen);
      CHECK_FALSE(c.belowTarget);
      CHECK(c.predictedPsnrDb >= target);
      CHECK(measured >= target - 0.5);
    }
}

TEST_CASE("a higher target never gets a coarser step, and a given step or termination is kept", "[engine][quality]") {
  const Scene scene = sceneWith("ct-bone");
  double previous = INFINITY;
  for (double target : {30.0, 40.0, 50.0}) {
    RenderSettings s;
    s.qualityDb = target;
    const SamplingChoice c = chooseSampling(scene, s);
    CHECK(c.stepMm <= previous);
    // Early termination is chosen between what leaves 12 dB below the target behind and a
    // transmission of 0.03 (a ray's last sample takes the rest: test_render_analytic).
    CHECK(c.ertAlpha >= 0.97 - 1e-12);
    CHECK(c.ertAlpha <= 1 - std::pow(10.0, -(target + 12) / 20) + 1e-12);
    previous = c.stepMm;
    // With a second field over the anatomy, what lies beyond a ray's end may be a dose surface:
    // early termination stays the safe one.
    Scene withDose = scene;
    withDose.add({"dose", FieldKind::Dose, head(), {}});
    CHECK(chooseSampling(withDose, s).ertAlpha == 1 - std::pow(10.0, -(target + 12) / 20));
  }
  RenderSettings given;
  given.stepMm = 0.3;
  given.ertAlpha = 0.95;
  const SamplingChoice kept = chooseSampling(scene, given);
  CHECK_FALSE(kept.chosen);
  CHECK(kept.stepMm == 0.3);
  CHECK(kept.ertAlpha == 0.95);
  RenderSettings stepOnly;
  stepOnly.stepMm = 0.3;
  CHECK(chooseSampling(scene, stepOnly).stepMm == 0.3);  // only early termination is chosen
  RenderSettings off;
  off.qualityDb = 0;
  CHECK(chooseSampling(scene, off).stepMm == 0.5 * minComponent(head()->grid().spacingMm));
}

TEST_CASE("the choice is the same on any thread count, and a frame samples as its view's choice says",
          "[engine][quality]") {
  // Copies of the volume have caches of their own, so each choice is worked out afresh.
  const TransferFunction bone = presetTransferFunction("ct-bone", head()->range(), guessHuOffset(*head()));
  const Camera view = Camera::orbit(head()->grid(), 200, 20, 1.3);
  SamplingChoice lookOne, lookThree, viewOne, viewThree;
  tbb::task_arena single(1), triple(3);
  single.execute([&] {
    const Scene copy = Scene::single(std::make_shared<const Volume>(*head()), bone);
    lookOne = chooseSampling(copy, {});
    viewOne = chooseSampling(copy, {}, view, {48, 40});
  });
  triple.execute([&] {
    const Scene copy = Scene::single(std::make_shared<const Volume>(*head()), bone);
    lookThree = chooseSampling(copy, {});
    viewThree = chooseSampling(copy, {}, view, {48, 40});
  });
  CHECK(lookOne.stepMm == lookThree.stepMm);
  CHECK(lookOne.predictedPsnrDb == lookThree.predictedPsnrDb);
  CHECK(viewOne.stepMm == viewThree.stepMm);
  CHECK(viewOne.predictedPsnrDb == viewThree.predictedPsnrDb);

  const Scene scene = Scene::single(head(), bone);
  Engine engine(scene, EngineOptions{2});
  FrameRequest r;
  r.scene = scene;
  r.size = {32, 32};
  r.refinement = Refinement::fromLevels(3);
  for (double azimuth : {0.0, 90.0, 200.0, 0.0}) {
    r.camera = Camera::orbit(head()->grid(), azimuth, 10, 1.2);
    RenderHandle h = engine.render(r, std::make_shared<ImageAssembler>(r.size, r.refinement));
    h.wait();
    const SamplingChoice expected = chooseSampling(scene, r.settings, r.camera, r.size);
    CHECK(h.stats().stepMm == expected.stepMm);
    CHECK(h.stats().ertAlpha == expected.ertAlpha);
    CHECK(h.stats().predictedPsnrDb == expected.predictedPsnrDb);
  }
  const SamplingChoice smooth = chooseSampling(sceneWith("ct-glass"), {});
  CHECK(smooth.stepMm > lookOne.stepMm);  // a gentle transfer function allows longer steps than a steep one
}

TEST_CASE("a small object meets the target too: the view's probes go where something can be seen",
          "[engine][quality]") {
  // A ball 6 voxels across whose transfer function shows only a thin shell at half its value:
  // at 256 × 256, seen from afar, it covers 36–64 pixels, of which a regular lattice over the
  // whole image (every 8th pixel each way) would probe one at most, and a coarse step passes
  // through the shell unseen.
  const auto ball = std::make_shared<const Volume>(makeSphere(64, 0.1, 1.0, 0.0));
  const Scene scene = Scene::single(
      ball, TransferFunction({{0.0, Vec3{1, 0.8, 0.6}}, {1.0, Vec3{0.9, 0.9, 1}}},
                             {{0.45, 0.0}, {0.5, 0.95}, {0.55, 0.0}}));
  for (double target : {40.0, 50.0})
    for (double azimuth : {0.0, 35.0}) {
      RenderSettings s;
      s.qualityDb = target;
      const Camera cam = Camera::orbit(ball->grid(), azimuth, 25, 0.6);
      const SamplingChoice c = chooseSampling(scene, s, cam, {256, 256});
      const double measured = psnrAgainstReference(scene, s, {256, 256}, cam);
      INFO("target " << target << " dB, azimuth " << azimuth << ": step " << c.stepMm << " mm, predicted "
                     << c.predictedPsnrDb << " dB, measured " << measured << " dB");
      CHECK_FALSE(c.belowTarget);
      CHECK(measured >= target - 0.5);
    }
}
