// The reference renderer: exact where the answer is known, and the fast path close to it.
#include <catch2/catch.hpp>

#include <cmath>

#include "render_test_util.hpp"
#include "tilecast/image_metrics.hpp"

using namespace tilecast;
using namespace tilecast::test;

TEST_CASE("the reference integrates a homogeneous slab to its closed form", "[engine][reference]") {
  Volume slab = makeBox({8, 8, 64}, {1, 1, 0.5}, 1.0);
  RenderSettings s;
  s.shade = false;
  s.background = {0.1, 0.2, 0.3};
  const Vec3 c{0.8, 0.4, 0.2};
  Image img = renderReference(slab, constantTf(c, 0.05), orthoAlongZ(6), s, {3, 3});
  const double tr = std::pow(0.95, 32);
  CHECK(img.pixel(1, 1)[0] == Approx(c.x * (1 - tr) + 0.1 * tr).epsilon(1e-6));
  CHECK(img.pixel(1, 1)[3] == Approx(1 - tr).epsilon(1e-6));
  s.mode = BlendMode::Xray;
  s.muPerMm = 0.05;
  s.muZeroValue = 0;
  Image x = renderReference(slab, TransferFunction(), orthoAlongZ(6), s, {3, 3});
  CHECK(x.valueAt(1, 1) == Approx(std::exp(-0.05 * 32)).epsilon(1e-6));
}

TEST_CASE("the fast renderer stays close to the reference", "[engine][reference]") {
  Volume v = makeSheppLogan(48);
  Camera cam = Camera::orbit(v.grid(), 30, 20, 1.2);
  for (BlendMode mode : {BlendMode::Composite, BlendMode::Mip, BlendMode::Xray}) {
    RenderSettings s;
    s.mode = mode;
    s.ertAlpha = 1;  // the reference never terminates early
    TransferFunction tf = presetTransferFunction("ct-soft-tissue", v.range(), guessHuOffset(v));
    Image fast = render(v, tf, cam, s, {48, 40});
    Image ref = renderReference(v, tf, cam, s, {48, 40});
    ImageDifference d = compareImages(fast, ref);
    INFO("mode " << toString(mode) << " PSNR " << d.psnrDb << " max " << d.maxAbsError);
    CHECK(d.psnrDb > 35);
    // A finer fast step gets closer: the error is discretisation, not a bias.
    s.stepMm = 0.25 * minComponent(v.grid().spacingMm);
    ImageDifference finer = compareImages(render(v, tf, cam, s, {48, 40}), ref);
    CHECK(finer.rmse <= d.rmse * 1.01);
  }
}
