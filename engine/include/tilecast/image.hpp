/// @file
/// Rendered images, their size, and image files.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <vector>

namespace tilecast {

/// Width and height of an image in pixels.
struct ImageSize {
  int width = 512, height = 512;
  bool operator==(const ImageSize&) const = default;
};

/// RGBA, 32-bit float per channel, row 0 at the top. Colour is composited over the background;
/// alpha is the accumulated opacity. `value` holds one scalar per pixel whose meaning depends on the
/// blend mode (the projected data value for MIP/MinIP/average, the transmission I for X-ray,
/// the ray parameter of the hit for isosurfaces, the accumulated opacity for composite).
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;
  std::vector<float> value;

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * h * 4, 0.f), value(std::size_t(w) * h, 0.f) {}
  float* pixel(int x, int y) { return &rgba[(std::size_t(y) * width + x) * 4]; }
  const float* pixel(int x, int y) const { return &rgba[(std::size_t(y) * width + x) * 4]; }
  float& valueAt(int x, int y) { return value[std::size_t(y) * width + x]; }
  float valueAt(int x, int y) const { return value[std::size_t(y) * width + x]; }
};

class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes by extension through OpenImageIO: .png/.tif (8-bit, sRGB-free linear 0..1 clamped, RGB or
/// RGBA), .exr (float RGBA). Throws ImageError naming the file.
void writeImage(const Image& image, const std::filesystem::path& file, bool withAlpha = false);
/// Reads any image OpenImageIO knows into RGBA float (value channel left zero). Throws ImageError.
Image readImage(const std::filesystem::path& file);

}  // namespace tilecast
