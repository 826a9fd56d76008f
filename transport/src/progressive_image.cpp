#include "tilecast/transport/progressive_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace tilecast::transport {

ProgressiveImage::ProgressiveImage(std::uint64_t epoch, int width, int height, Refinement refinement)
    : m_epoch(epoch), m_width(width), m_height(height), m_refinement(refinement),
      m_tiles(width, height, refinement.tileSize) {
  refinement.validate();
  m_pixels.assign(std::size_t(width) * height * 4, 0);
  m_best.assign(std::size_t(m_tiles.count()), -1);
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
  if (!m_tiles.contains(r.tileX, r.tileY)) throw DecodeError("tile record: tile outside this frame");
  std::int8_t& best = m_best[std::size_t(m_tiles.indexOf(r.tileX, r.tileY))];
  const TileRect tile = m_tiles.tile(r.tileX, r.tileY);
  auto pixel = [&](int x, int y) { return &m_pixels[(std::size_t(tile.y0 + y) * m_width + tile.x0 + x) * 4]; };
  if (fromSnapshot && r.level == 0 && best >= 0) {
    // A snapshot restates the tile from level 0: forget what we had so counts stay right.
    for (int k = 0; k <= best; ++k) m_known -= m_refinement.newPixels(tile.width, tile.height, k);
    best = -1;
  }
  if (r.level <= best) return;  // a repeat (a snapshot overlapping the stream): nothing new
  if (r.level != best + 1) throw DecodeError("tile record: level " + std::to_string(r.level) + " arrived before level " +
                                             std::to_string(best + 1));
  if (r.fill()) {
    if (int(r.pixelCount) != tile.width * tile.height || r.pixels.size() != bytesPerPixel(r.format))
      throw DecodeError("tile record: fill does not match the tile");
    std::uint8_t value[4];
    toRgba8(r, 0, value);
    for (int y = 0; y < tile.height; ++y)
      for (int x = 0; x < tile.width; ++x) std::memcpy(pixel(x, y), value, 4);
    best = std::int8_t(m_refinement.levels - 1);  // every level is known: the tile is complete
    m_known += std::int64_t(tile.width) * tile.height;
    return;
  }
  if (int(r.pixelCount) != m_refinement.newPixels(tile.width, tile.height, r.level) ||
      r.pixels.size() != r.rawSize())
    throw DecodeError("tile record: pixel count does not match the tile");
  std::size_t n = 0;
  forEachNewPixel(m_refinement, tile.width, tile.height, r.level, [&](int x, int y) { toRgba8(r, n++, pixel(x, y)); });
  best = std::int8_t(r.level);
  m_known += std::int64_t(r.pixelCount);
}

std::vector<std::uint8_t> ProgressiveImage::rgba8(Fill fill) const {
  std::vector<std::uint8_t> out(m_pixels.size());
  for (int t = 0; t < m_tiles.count(); ++t) tileRgba8(t, fill, out.data());
  return out;
}

void ProgressiveImage::tileRgba8(int t, Fill fill, std::uint8_t* image) const {
  const TileRect tile = m_tiles.tile(t);
  auto known = [&](int x, int y) { return &m_pixels[(std::size_t(tile.y0 + y) * m_width + tile.x0 + x) * 4]; };
  auto out = [&](int x, int y) { return &image[(std::size_t(tile.y0 + y) * m_width + tile.x0 + x) * 4]; };
  const int level = m_best[std::size_t(t)];
  for (int y = 0; y < tile.height; ++y) std::memcpy(out(0, y), known(0, y), std::size_t(tile.width) * 4);
  if (level < 0 || level == m_refinement.levels - 1) return;
  const int s = m_refinement.stride(level);
  forEachReplicatedPixel(m_refinement, tile.width, tile.height, level, [&](int x, int y, int sx, int sy) {
    std::uint8_t* dst = out(x, y);
    if (fill == Fill::Replicate) {
      std::memcpy(dst, known(sx, sy), 4);
      return;
    }
    // Bilinear between the lattice points of this tile around (x, y), clamped at its edge.
    const int sx1 = std::min(sx + s, ((tile.width - 1) / s) * s), sy1 = std::min(sy + s, ((tile.height - 1) / s) * s);
    const float fx = sx1 > sx ? float(x - sx) / float(sx1 - sx) : 0.f;
    const float fy = sy1 > sy ? float(y - sy) / float(sy1 - sy) : 0.f;
    for (int c = 0; c < 4; ++c) {
      float top = known(sx, sy)[c] + fx * float(known(sx1, sy)[c] - known(sx, sy)[c]);
      float bottom = known(sx, sy1)[c] + fx * float(known(sx1, sy1)[c] - known(sx, sy1)[c]);
      dst[c] = std::uint8_t(std::lround(top + fy * (bottom - top)));
    }
  });
}

}  // namespace tilecast::transport
