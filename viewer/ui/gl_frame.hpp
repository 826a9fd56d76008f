// The frame as an OpenGL texture, refreshed row band by row band as tiles arrive, and the
// window's pixels read back for screenshots. UI thread only, with the window's context current.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/frame_view.hpp"

namespace tilecast::viewer {

class FrameTexture {
 public:
  FrameTexture() = default;
  ~FrameTexture();
  FrameTexture(const FrameTexture&) = delete;
  FrameTexture& operator=(const FrameTexture&) = delete;

  /// Uploads what changed in `frame` since the last call; returns the bytes uploaded.
  std::size_t update(FrameView& frame);
  /// The GL texture name, 0 before the first frame.
  unsigned id() const { return m_texture; }
  int width() const { return m_width; }
  int height() const { return m_height; }

 private:
  unsigned m_texture = 0;
  int m_width = 0, m_height = 0;
};

/// RGB8 of the window's back buffer, row 0 at the top (read after drawing, before the swap).
std::vector<std::uint8_t> readWindowRgb(int width, int height);
/// Writes an RGB8 or RGBA8 buffer (`channels` 3 or 4) as a PNG, RGB unless withAlpha, the way
/// `tilecast render` writes its images. Throws std::runtime_error naming the file.
void writePng(const std::string& file, const std::vector<std::uint8_t>& pixels, int width, int height, int channels,
              bool withAlpha = false);

/// Draws the texture at an integer position, one texel per pixel, without blending, so the
/// window shows exactly the frame's colours (the frame is already composited over its
/// background; its alpha is the accumulated opacity, not a coverage to blend with).
void drawFrameExactly(unsigned texture, int x, int y, int width, int height);

}  // namespace tilecast::viewer
