#include "gl_frame.hpp"

#include <algorithm>
#include <stdexcept>

#include <GL/gl.h>
#include <imgui.h>

#include "tilecast/image.hpp"

namespace tilecast::viewer {

FrameTexture::~FrameTexture() {
  if (m_texture) glDeleteTextures(1, &m_texture);
}

std::size_t FrameTexture::update(FrameView& frame) {
  if (frame.width() == 0) return 0;
  const bool resized = frame.takeResized();
  const DirtyRows dirty = frame.takeDirty();
  if (!m_texture) {
    glGenTextures(1, &m_texture);
    glBindTexture(GL_TEXTURE_2D, m_texture);
    // Nearest, so a texel is a pixel: the screenshot of the frame is the frame.
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  glBindTexture(GL_TEXTURE_2D, m_texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const std::uint8_t* pixels = frame.display().data();
  if (resized || m_width != frame.width() || m_height != frame.height()) {
    m_width = frame.width();
    m_height = frame.height();
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, m_width, m_height, 0, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
    return std::size_t(m_width) * m_height * 4;
  }
  if (dirty.empty()) return 0;
  const std::size_t rowBytes = std::size_t(m_width) * 4;
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, dirty.y0, m_width, dirty.y1 - dirty.y0, GL_RGBA, GL_UNSIGNED_BYTE,
                  pixels + std::size_t(dirty.y0) * rowBytes);
  return std::size_t(dirty.y1 - dirty.y0) * rowBytes;
}

std::vector<std::uint8_t> readWindowRgb(int width, int height) {
  std::vector<std::uint8_t> upsideDown(std::size_t(width) * height * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, upsideDown.data());
  // GL's row 0 is the bottom one.
  std::vector<std::uint8_t> out(upsideDown.size());
  const std::size_t row = std::size_t(width) * 3;
  for (int y = 0; y < height; ++y)
    std::copy_n(&upsideDown[std::size_t(height - 1 - y) * row], row, &out[std::size_t(y) * row]);
  return out;
}

void writePng(const std::string& file, const std::vector<std::uint8_t>& pixels, int width, int height, int channels,
              bool withAlpha) {
  Image img(width, height);
  for (std::size_t i = 0, n = std::size_t(width) * height; i < n; ++i) {
    for (int c = 0; c < 4; ++c)
      img.rgba[4 * i + std::size_t(c)] = c < channels ? float(pixels[std::size_t(channels) * i + std::size_t(c)]) / 255.f : 1.f;
  }
  try {
    writeImage(img, file, withAlpha);
  } catch (const ImageError& e) {
    throw std::runtime_error(e.what());
  }
}

namespace {
void disableBlending(const ImDrawList*, const ImDrawCmd*) { glDisable(GL_BLEND); }
}  // namespace

void drawFrameExactly(unsigned texture, int x, int y, int width, int height) {
  ImDrawList* list = ImGui::GetBackgroundDrawList();
  list->AddCallback(disableBlending, nullptr);
  list->AddImage(reinterpret_cast<ImTextureID>(std::uintptr_t(texture)), ImVec2(float(x), float(y)),
                 ImVec2(float(x + width), float(y + height)));
  list->AddCallback(ImDrawCallback_ResetRenderState, nullptr);
}

}  // namespace tilecast::viewer
