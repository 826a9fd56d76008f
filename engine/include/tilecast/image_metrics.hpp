/// @file
/// Comparing two images: the error measures the time-vs-error benchmark reports.
#pragma once

#include "tilecast/image.hpp"

namespace tilecast {

/// How far one image is from another (compareImages).
struct ImageDifference {
  double rmse = 0;          ///< over the R, G and B channels of every pixel, values in 0..1
  double psnrDb = 0;        ///< 20·log10(1 / rmse); +infinity for identical images
  double maxAbsError = 0;   ///< the largest |a − b| of any colour channel
  double threshold = 0;
  double fractionOver = 0;  ///< of pixels whose largest channel error exceeds `threshold`
  Image heatMap;            ///< per pixel, the largest channel error mapped black → red → yellow → white
};

/// Throws std::invalid_argument if the sizes differ or an image is empty. NaN counts as an error of 1.
ImageDifference compareImages(const Image& a, const Image& b, double threshold = 1.0 / 255.0);

}  // namespace tilecast
