// Writes the DICOM series the consumer test loads through the installed package: 4 axial slices
// of 3 × 4 pixels (PixelSpacing 0.5 \ 0.75 mm), 2.5 mm apart from (−10, 20, −30), slice k storing
// 1000 + 10k with a rescale intercept of −1024, written in reverse file-name order.
// Usage: tilecast_write_series DIR
#include <cstdio>
#include <exception>
#include <string>

#include "../engine/dicom_test_util.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: tilecast_write_series DIR\n");
    return 2;
  }
  try {
    const dicomtest::fs::path dir = argv[1];
    dicomtest::fs::create_directories(dir);
    constexpr int kSlices = 4;
    for (int k = 0; k < kSlices; ++k) {
      dicomtest::Slice s;
      s.positionMm = {-10, 20, -30 + 2.5 * k};
      s.fill = std::uint16_t(1000 + 10 * k);
      s.instance = k + 1;
      s.write(dir / ("im" + std::to_string(kSlices - k) + ".dcm"));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tilecast_write_series: %s\n", e.what());
    return 1;
  }
  return 0;
}
