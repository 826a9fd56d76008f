#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "setup/tf_table.hpp"
#include "tilecast/transfer_function.hpp"

using namespace tilecast;

TEST_CASE("transfer functions interpolate linearly and clamp at the ends", "[engine][tf]") {
  TransferFunction tf({{0, {0, 0, 0}}, {100, {1, 0.5, 0.25}}}, {{10, 0}, {50, 0.8}});
  CHECK(tf.colour(50).x == Approx(0.5));
  CHECK(tf.colour(50).y == Approx(0.25));
  CHECK(tf.colour(-5).x == 0);
  CHECK(tf.colour(500).z == Approx(0.25));
  CHECK(tf.alpha(30) == Approx(0.4));
  CHECK(tf.alpha(0) == 0);
  CHECK(tf.alpha(90) == Approx(0.8));
  CHECK(tf.domain().lo == 0);
  CHECK(tf.domain().hi == 100);
}

TEST_CASE("opacity is per unit length: step changes do not change the slab", "[engine][tf]") {
  TransferFunction tf({{0, {1, 1, 1}}}, {{0, 0.3}}, 2.0);  // 30% over 2 mm
  double sigma = tf.sigmaPerMm(0);
  CHECK(1 - std::exp(-sigma * 2.0) == Approx(0.3));
  // Two half steps absorb exactly what one full step does.
  detail::TfTable full(tf, {0, 1}, 1.0), half(tf, {0, 1}, 0.5);
  double a = full.lookup(0.5f).alpha, h = half.lookup(0.5f).alpha;
  CHECK((1 - h) * (1 - h) == Approx(1 - a).epsilon(1e-6));
  // Opacity 1 is an infinite extinction: the first sample is opaque, not NaN.
  TransferFunction opaque({{0, {1, 1, 1}}}, {{0, 1.0}});
  CHECK(std::isinf(opaque.sigmaPerMm(0)));
  CHECK(detail::TfTable(opaque, {0, 1}, 0.1).lookup(0.f).alpha == 1.f);
  // Near-zero opacity stays accurate (no 1 - (1 - tiny) cancellation).
  TransferFunction faint({{0, {1, 1, 1}}}, {{0, 1e-9}});
  CHECK(faint.sigmaPerMm(0) == Approx(1e-9).epsilon(1e-6));
  CHECK(detail::rescaleAlpha(1e-7f, 0.5f) == Approx(5e-8).epsilon(1e-4));
}

TEST_CASE("the tabulated function matches the exact one", "[engine][tf]") {
  TransferFunction tf = presetTransferFunction("ct-bone", {-1000, 3000});
  detail::TfTable table(tf, {-1000, 3000}, 0.5);
  for (double v = -1000; v <= 3000; v += 7.3) {
    auto e = table.lookup(float(v));
    double exactAlpha = -std::expm1(-tf.sigmaPerMm(v) * 0.5);
    REQUIRE(e.alpha == Approx(exactAlpha).margin(2e-3));
    REQUIRE(e.r == Approx(tf.colour(v).x).margin(2e-3));
  }
}

TEST_CASE("presets exist and the CT ones follow the HU offset", "[engine][tf]") {
  for (const auto& name : presetNames()) CHECK_NOTHROW(presetTransferFunction(name, {0, 4095}));
  for (const char* required : {"ct-bone", "ct-skin", "ct-soft-tissue", "mri", "grayscale"})
    CHECK_NOTHROW(presetTransferFunction(required, {0, 1}));
  auto hu = presetTransferFunction("ct-bone", {0, 1}, 0);
  auto shifted = presetTransferFunction("ct-bone", {0, 1}, 1000);
  CHECK(shifted.alpha(1700) == Approx(hu.alpha(700)));
  auto gray = presetTransferFunction("grayscale", {100, 300});
  CHECK(gray.colour(200).x == Approx(0.5));
  CHECK(gray.alpha(100) == 0);
  CHECK_THROWS_WITH(presetTransferFunction("nope", {0, 1}), Catch::Contains("ct-bone"));
}

TEST_CASE("transfer function JSON: valid and malformed", "[engine][tf]") {
  auto tf = parseTransferFunction(R"({"unitLengthMm": 2, "colour": [[0, 0, 0, 0], [10, 1, 1, 1]],
                                      "opacity": [[0, 0], [10, 0.5]]})",
                                  {0, 10});
  CHECK(tf.unitLengthMm() == 2);
  CHECK(tf.alpha(5) == Approx(0.25));
  auto rel = parseTransferFunction(R"({"relative": true, "color": [[0, 0, 0, 0], [1, 1, 1, 1]],
                                       "opacity": [[0, 0], [1, 1]]})",
                                   {100, 200});
  CHECK(rel.colour(150).x == Approx(0.5));
  CHECK_THROWS_WITH(parseTransferFunction("{", {0, 1}), Catch::Contains("JSON"));
  CHECK_THROWS_WITH(parseTransferFunction(R"({"colour": [[0,0,0,0]]})", {0, 1}), Catch::Contains("opacity"));
  CHECK_THROWS_WITH(parseTransferFunction(R"({"colour": [[0,0,0]], "opacity": [[0, 0]]})", {0, 1}),
                    Catch::Contains("colour"));
  CHECK_THROWS_WITH(parseTransferFunction(R"({"colour": [[0,0,0,0]], "opacity": [[5, 0], [1, 0]]})", {0, 1}),
                    Catch::Contains("decrease"));
  CHECK_THROWS_WITH(parseTransferFunction(R"({"colour": [[0,0,0,0]], "opacity": [[0, 1.5]]})", {0, 1}),
                    Catch::Contains("alpha"));
  CHECK_THROWS_WITH(parseTransferFunction(R"({"colour": [[0,2,0,0]], "opacity": [[0, 1]]})", {0, 1}),
                    Catch::Contains("colour"));
  CHECK_THROWS_WITH(loadTransferFunction("/nonexistent/tf.json", {0, 1}), Catch::Contains("/nonexistent/tf.json"));
}

TEST_CASE("the entries a value range reads are exactly those its lookups weigh", "[engine][tf][skip]") {
  const TransferFunction tf({{-200, {0, 0, 0}}, {900, {1, 1, 1}}}, {{-200, 0}, {100, 0.3}, {900, 0.9}});
  const detail::TfTable table(tf, {-1000, 3000}, 0.5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(-1100, 3100), width(0, 40);
  for (int trial = 0; trial < 20000; ++trial) {
    const float lo = value(rng), hi = trial % 10 == 0 ? lo : lo + width(rng);
    const detail::TfTable::EntrySpan span = table.entriesRead(lo, hi);
    for (int k = 0; k <= 8; ++k) {
      const float v = k == 8 ? hi : lo + (hi - lo) * float(k) / 8;  // includes both ends
      const float u = table.position(v);
      const int i = int(u);
      INFO("range [" << lo << ", " << hi << "], value " << v << ", position " << u);
      REQUIRE(span.first <= i);
      REQUIRE(i <= span.last);
      if (u > float(i)) REQUIRE(i + 1 <= span.last);  // the next entry has weight
    }
  }
  // Wholly below the table (its first point is the function's first): entry 0 alone.
  const detail::TfTable::EntrySpan below = table.entriesRead(-1000, -200);
  CHECK(below.first == 0);
  CHECK(below.last == 0);
  CHECK(table.entry(0).alpha == 0.f);
  CHECK(table.entriesReadIntegrated(-1000, -200).last == 0);
}
