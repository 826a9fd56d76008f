#include "tilecast/image.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include <OpenImageIO/imageio.h>

namespace tilecast {

namespace {
bool isFloatFormat(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".exr" || ext == ".hdr" || ext == ".pfm";
}
}  // namespace

void writeImage(const Image& image, const std::filesystem::path& file, bool withAlpha) {
  if (image.width <= 0 || image.height <= 0) throw ImageError(file.string() + ": the image is empty");
  auto out = OIIO::ImageOutput::create(file.string());
  if (!out) throw ImageError(file.string() + ": no image writer for this file type (" + OIIO::geterror() + ")");
  int channels = withAlpha ? 4 : 3;
  bool asFloat = isFloatFormat(file);
  OIIO::ImageSpec spec(image.width, image.height, channels, asFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  if (!out->open(file.string(), spec)) throw ImageError(file.string() + ": " + out->geterror());
  std::size_t n = std::size_t(image.width) * image.height;
  bool ok;
  if (asFloat) {
    std::vector<float> px(n * channels);
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < channels; ++c) px[i * channels + c] = image.rgba[i * 4 + c];
    ok = out->write_image(OIIO::TypeDesc::FLOAT, px.data());
  } else {
    std::vector<unsigned char> px(n * channels);
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < channels; ++c) {
        float v = image.rgba[i * 4 + c];
        v = std::isnan(v) ? 0.f : std::clamp(v, 0.f, 1.f);
        px[i * channels + c] = static_cast<unsigned char>(std::lround(v * 255.f));
      }
    ok = out->write_image(OIIO::TypeDesc::UINT8, px.data());
  }
  if (!ok || !out->close()) throw ImageError(file.string() + ": " + out->geterror());
}

Image readImage(const std::filesystem::path& file) {
  auto in = OIIO::ImageInput::open(file.string());
  if (!in) throw ImageError(file.string() + ": cannot read image (" + OIIO::geterror() + ")");
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || std::int64_t(spec.width) * spec.height > (std::int64_t(1) << 28))
    throw ImageError(file.string() + ": unsupported image size");
  int channels = spec.nchannels;
  std::vector<float> px(std::size_t(spec.width) * spec.height * channels);
  if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, px.data()))
    throw ImageError(file.string() + ": " + in->geterror());
  Image image(spec.width, spec.height);
  for (std::size_t i = 0; i < std::size_t(spec.width) * spec.height; ++i) {
    for (int c = 0; c < 3; ++c) image.rgba[i * 4 + c] = px[i * channels + std::min(c, channels - 1)];
    image.rgba[i * 4 + 3] = channels >= 4 ? px[i * channels + 3] : 1.f;
  }
  return image;
}

}  // namespace tilecast
