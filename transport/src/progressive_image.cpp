#include "tilecast/transport/progressive_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace tilecast::transport {

ProgressiveImage::ProgressiveImage(std::uint64_t epoch, int width, int height, Refinement refinement)
    : m_epoch(epoch), m_width(width), m_height(height), m_refinement(refinement) {
  refinement.validate();
  m_tilesX = (width + refinement.tileSize - 1) / refinement.tileSize;
  m_tilesY = (height + refinement.tileSize - 1) / refinement.tileSize;
  m_pixels.assign(std::size_t(width) * height * 4, 0);
  m_best.assign(std::size_t(m_tilesX) * m_tilesY, -1);
}

namespace {

// One wire pixel as RGBA8 (RGBA32F is rounded and clamped as the sender's RGBA8 would be).
void toRgba8(const TileRecord& r, std::size_t n, std::uint8_t* dst) {
  if (r.format == PixelFormat::Rgba8) {
    std::memcpy(dst, r.pixels.data() + 4 * n, 4);
    return;
  }
  for (int c = 0; c < 4; ++c) {
    float v;
    std::memcpy(&v, r.pixels.data() + 16 * n + 4 * c, 4);
    dst[c] = !(v > 0.f) ? 0 : v >= 1.f ? 255 : std::uint8_t(std::lround(v * 255.f));
  }
}

}  // namespace

void ProgressiveImage::apply(const TileRecord& r, bool fromSnapshot) {
  if (r.tileX >= m_tilesX || r.tileY >= m_tilesY) throw DecodeError("tile record: tile outside this frame");
  std::int8_t& best = m_best[std::size_t(r.tileY * m_tilesX + r.tileX)];
  const int ts = m_refinement.tileSize;
  const int x0 = r.tileX * ts, y0 = r.tileY * ts;
  const int w = std::min(ts, m_width - x0), h = std::min(ts, m_height - y0);
  if (fromSnapshot && r.level == 0 && best >= 0) {
    // A snapshot restates the tile from level 0: forget what we had so counts stay right.
    for (int k = 0; k <= best; ++k) m_known -= m_refinement.newPixels(w, h, k);
    best = -1;
  }
  if (r.level <= best) return;  // a repeat (a snapshot overlapping the stream): nothing new
  if (r.level != best + 1) throw DecodeError("tile record: level " + std::to_string(r.level) + " arrived before level " +
                                             std::to_string(best + 1));
  if (r.fill()) {
    if (int(r.pixelCount) != w * h || r.pixels.size() != bytesPerPixel(r.format))
      throw DecodeError("tile record: fill does not match the tile");
    std::uint8_t pixel[4];
    toRgba8(r, 0, pixel);
    for (int ty = 0; ty < h; ++ty)
      for (int tx = 0; tx < w; ++tx) std::memcpy(&m_pixels[(std::size_t(y0 + ty) * m_width + x0 + tx) * 4], pixel, 4);
    best = std::int8_t(m_refinement.levels - 1);  // every level is known: the tile is complete
    m_known += std::int64_t(w) * h;
    return;
  }
  if (int(r.pixelCount) != m_refinement.newPixels(w, h, r.level))
    throw DecodeError("tile record: pixel count does not match the tile");
  const int s = m_refinement.stride(r.level);
  std::size_t n = 0;
  for (int ty = 0; ty < h; ty += s) {
    const bool coarseRow = r.level > 0 && ty % (2 * s) == 0;
    for (int tx = coarseRow ? s : 0; tx < w; tx += coarseRow ? 2 * s : s, ++n)
      toRgba8(r, n, &m_pixels[(std::size_t(y0 + ty) * m_width + x0 + tx) * 4]);
  }
  best = std::int8_t(r.level);
  m_known += std::int64_t(r.pixelCount);
}

std::vector<std::uint8_t> ProgressiveImage::rgba8(Fill fill) const {
  std::vector<std::uint8_t> out = m_pixels;
  const int ts = m_refinement.tileSize;
  for (int ty = 0; ty < m_tilesY; ++ty)
    for (int tx = 0; tx < m_tilesX; ++tx) {
      const int level = m_best[std::size_t(ty * m_tilesX + tx)];
      if (level < 0 || level == m_refinement.levels - 1) continue;
      const int s = m_refinement.stride(level);
      const int x0 = tx * ts, y0 = ty * ts;
      const int w = std::min(ts, m_width - x0), h = std::min(ts, m_height - y0);
      auto known = [&](int x, int y) { return &m_pixels[(std::size_t(y0 + y) * m_width + x0 + x) * 4]; };
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int sx = x - x % s, sy = y - y % s;
          if (sx == x && sy == y) continue;
          std::uint8_t* dst = &out[(std::size_t(y0 + y) * m_width + x0 + x) * 4];
          if (fill == Fill::Replicate) {
            std::memcpy(dst, known(sx, sy), 4);
            continue;
          }
          // Bilinear between the lattice points of this tile around (x, y), clamped at its edge.
          const int sx1 = std::min(sx + s, ((w - 1) / s) * s), sy1 = std::min(sy + s, ((h - 1) / s) * s);
          const float fx = sx1 > sx ? float(x - sx) / float(sx1 - sx) : 0.f;
          const float fy = sy1 > sy ? float(y - sy) / float(sy1 - sy) : 0.f;
          for (int c = 0; c < 4; ++c) {
            float top = known(sx, sy)[c] + fx * float(known(sx1, sy)[c] - known(sx, sy)[c]);
            float bottom = known(sx, sy1)[c] + fx * float(known(sx1, sy1)[c] - known(sx, sy1)[c]);
            dst[c] = std::uint8_t(std::lround(top + fy * (bottom - top)));
          }
        }
    }
  return out;
}

}  // namespace tilecast::transport
