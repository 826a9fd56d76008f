#include "tilecast/image_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace tilecast {

ImageDifference compareImages(const Image& a, const Image& b, double threshold) {
  if (a.width <= 0 || a.height <= 0) throw std::invalid_argument("compare: the first image is empty");
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument("compare: sizes differ (" + std::to_string(a.width) + "x" + std::to_string(a.height) +
                                " vs " + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
  ImageDifference d;
  d.threshold = threshold;
  const std::size_t n = std::size_t(a.width) * a.height;
  std::vector<double> worst(n, 0.0);
  double sum = 0;
  std::size_t over = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      double e = std::abs(double(a.rgba[i * 4 + c]) - double(b.rgba[i * 4 + c]));
      if (std::isnan(e)) e = 1.0;  // a NaN pixel is as wrong as a pixel can be
      sum += e * e;
      worst[i] = std::max(worst[i], e);
    }
    d.maxAbsError = std::max(d.maxAbsError, worst[i]);
    over += worst[i] > threshold;
  }
  d.rmse = std::sqrt(sum / double(3 * n));
  d.psnrDb = d.rmse > 0 ? 20 * std::log10(1.0 / d.rmse) : std::numeric_limits<double>::infinity();
  d.fractionOver = double(over) / double(n);
  // Scaled to the largest error (but never finer than the threshold), so small errors still show.
  const double scale = std::max(d.maxAbsError, threshold);
  d.heatMap = Image(a.width, a.height);
  for (std::size_t i = 0; i < n; ++i) {
    const float t = scale > 0 ? float(worst[i] / scale) : 0.f;
    float* px = &d.heatMap.rgba[i * 4];
    px[0] = std::min(1.f, 3 * t);
    px[1] = std::clamp(3 * t - 1, 0.f, 1.f);
    px[2] = std::clamp(3 * t - 2, 0.f, 1.f);
    px[3] = 1.f;
    d.heatMap.value[i] = float(worst[i]);
  }
  return d;
}

}  // namespace tilecast
