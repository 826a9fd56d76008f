// The editor's transfer function: edits keep the points in order and in range, the JSON sent to
// the server parses back to the same function, and window/level ramps sit where asked.
#include <catch2/catch.hpp>

#include "model/tf_model.hpp"

using namespace tilecast;
using namespace tilecast::viewer;

namespace {
const ValueRange kRange{0, 1000};

EditableTf threePoints() {
  EditableTf tf;
  tf.colour = {{0, {0, 0, 0}}, {1000, {1, 1, 1}}};
  tf.opacity = {{100, 0}, {500, 0.5}, {900, 1}};
  return tf;
}
}  // namespace

TEST_CASE("a moved point stays between its neighbours and inside [0, 1]", "[viewer][tf]") {
  EditableTf tf = threePoints();
  moveOpacityPoint(tf, 1, 2000, 1.7, kRange);
  CHECK(tf.opacity[1].value == 900);
  CHECK(tf.opacity[1].alpha == 1);
  moveOpacityPoint(tf, 0, -50, -1, kRange);
  CHECK(tf.opacity[0].value == 0);
  CHECK(tf.opacity[0].alpha == 0);
  CHECK_NOTHROW(tf.build());
}

TEST_CASE("added points go in order; the last point cannot be removed", "[viewer][tf]") {
  EditableTf tf = threePoints();
  CHECK(addOpacityPoint(tf, 300, 0.2, kRange) == 1);
  CHECK(tf.opacity.size() == 4);
  CHECK(addColourPoint(tf, 500, kRange) == 1);
  CHECK(tf.colour[1].rgb.x == Approx(0.5));  // the colour the function had there
  while (tf.opacity.size() > 1) REQUIRE(removeOpacityPoint(tf, 0));
  CHECK_FALSE(removeOpacityPoint(tf, 0));
  CHECK_FALSE(removeColourPoint(tf, 7));
}

TEST_CASE("the JSON sent to the server is the same function", "[viewer][tf]") {
  const TransferFunction preset = presetTransferFunction("ct-bone", {-1024, 3071}, 0);
  const EditableTf tf = EditableTf::from(preset);
  const EditableTf back = EditableTf::fromJson(tf.toJson(), {-1024, 3071});
  REQUIRE(back.opacity.size() == preset.opacityPoints().size());
  for (std::size_t i = 0; i < back.opacity.size(); ++i) {
    CHECK(back.opacity[i].value == preset.opacityPoints()[i].value);
    CHECK(back.opacity[i].alpha == preset.opacityPoints()[i].alpha);
  }
  for (double v : {-500.0, 155.5, 299.0, 1200.0}) {
    CHECK(back.build().colour(v).y == preset.colour(v).y);
    CHECK(back.build().sigmaPerMm(v) == preset.sigmaPerMm(v));
  }
}

TEST_CASE("a window/level ramp is transparent below the window and reaches its opacity above it", "[viewer][tf]") {
  const EditableTf tf = windowLevelTf(1040, 400, 0.6);
  const TransferFunction f = tf.build();
  CHECK(f.alpha(800) == 0);
  CHECK(f.alpha(1040) == Approx(0.3));
  CHECK(f.alpha(1300) == Approx(0.6));
  CHECK(f.colour(1040).x == Approx(0.5));
  REQUIRE(ctWindows().size() == 4);
  CHECK(ctWindows()[2].name == "lung");
}

TEST_CASE("points that do not make a function are refused when built", "[viewer][tf]") {
  EditableTf tf = threePoints();
  tf.opacity[0].value = 2000;  // out of order, as no edit function leaves it
  CHECK_THROWS_AS(tf.build(), TransferFunctionError);
}
