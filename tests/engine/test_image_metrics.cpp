#include <catch2/catch.hpp>

#include <cmath>

#include "tilecast/image_metrics.hpp"

using namespace tilecast;

TEST_CASE("image differences: identical, known offsets, NaN, size mismatch", "[engine][metrics]") {
  Image a(8, 4), b(8, 4);
  for (std::size_t i = 0; i < a.rgba.size(); ++i) a.rgba[i] = b.rgba[i] = float(i % 13) / 13.f;
  ImageDifference same = compareImages(a, b);
  CHECK(same.rmse == 0);
  CHECK(std::isinf(same.psnrDb));
  CHECK(same.fractionOver == 0);

  // Every red value off by 0.1 (green, blue exact): RMSE = sqrt(0.01 / 3), one channel in three.
  for (std::size_t i = 0; i < b.rgba.size(); i += 4) b.rgba[i] += 0.1f;
  ImageDifference d = compareImages(a, b, 0.05);
  CHECK(d.rmse == Approx(std::sqrt(0.01 / 3)).epsilon(1e-5));
  CHECK(d.psnrDb == Approx(20 * std::log10(1 / std::sqrt(0.01 / 3))).epsilon(1e-5));
  CHECK(d.maxAbsError == Approx(0.1).epsilon(1e-5));
  CHECK(d.fractionOver == 1.0);
  CHECK(compareImages(a, b, 0.2).fractionOver == 0.0);
  CHECK(d.heatMap.width == 8);
  CHECK(d.heatMap.pixel(3, 2)[0] == Approx(1.f));  // the worst error maps to the top of the scale

  // One pixel wrong by NaN: counted as an error of 1, not propagated.
  Image c = a;
  c.pixel(1, 1)[2] = NAN;
  ImageDifference n = compareImages(a, c);
  CHECK(std::isfinite(n.rmse));
  CHECK(n.maxAbsError == 1.0);
  CHECK(n.fractionOver == Approx(1.0 / 32));

  CHECK_THROWS_AS(compareImages(a, Image(4, 8)), std::invalid_argument);
  CHECK_THROWS_AS(compareImages(Image(), Image()), std::invalid_argument);
}
