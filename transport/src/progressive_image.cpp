#include "tilecast/transport/progressive_image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "tilecast/parameters.hpp"

namespace tilecast::transport {

ProgressiveImage::ProgressiveImage(std::uint64_t epoch, int width, int height, Refinement refinement)
    : m_epoch(epoch), m_width(width), m_height(height), m_refinement(refinement) {
  refinement.validate();
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide)
    throw std::invalid_argument("progressive image: " + std::to_string(width) + "x" + std::to_string(height) +
                                " is outside 1.." + std::to_string(kMaxImageSide) + " a side");
  m_tiles = TileGrid(width, height, refinement.tileSize);
  m_bands.resize(std::size_t(m_tiles.tilesY()));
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

ProgressiveImage::Band& ProgressiveImage::band(int tileY) {
  Band& b = m_bands[std::size_t(tileY)];
  if (b.best.empty()) {
    const int rows = std::min(m_refinement.tileSize, m_height - tileY * m_refinement.tileSize);
    b.pixels.assign(std::size_t(m_width) * std::size_t(rows) * 4, 0);
    b.best.assign(std::size_t(m_tiles.tilesX()), -1);
  }
  return b;
}

int ProgressiveImage::bestLevel(int tileX, int tileY) const {
  if (!m_tiles.contains(tileX, tileY)) return -1;
  const Band& b = m_bands[std::size_t(tileY)];
  return b.best.empty() ? -1 : b.best[std::size_t(tileX)];
}

std::size_t ProgressiveImage::allocatedBytes() const {
  std::size_t n = m_bands.capacity() * sizeof(Band);
  for (const Band& b : m_bands) n += b.pixels.capacity() + b.best.capacity();
  return n;
}

void ProgressiveImage::apply(const TileRecord& r, bool fromSnapshot) {
  // Every check comes before any change: a rejected record leaves the image as it was.
  if (m_width == 0 || !m_tiles.contains(r.tileX, r.tileY)) throw DecodeError("tile record: tile outside this frame");
  if (r.level >= m_refinement.levels)
    throw DecodeError("tile record: level " + std::to_string(r.level) + " in a frame of " +
                      std::to_string(m_refinement.levels) + " levels");
  const TileRect tile = m_tiles.tile(r.tileX, r.tileY);
  if (r.fill()) {
    if (r.level != 0 || std::int64_t(r.pixelCount) != std::int64_t(tile.width) * tile.height ||
        r.pixels.size() != bytesPerPixel(r.format))
      throw DecodeError("tile record: fill does not match the tile");
  } else if (std::int64_t(r.pixelCount) != m_refinement.newPixels(tile.width, tile.height, r.level) ||
             r.pixels.size() != r.rawSize()) {
    throw DecodeError("tile record: pixel count does not match the tile");
  }
  Band& b = band(r.tileY);
  std::int8_t& best = b.best[std::size_t(r.tileX)];
  const bool restart = fromSnapshot && r.level == 0 && best >= 0;
  const int from = restart ? -1 : best;
  if (r.level <= from) return;  // a repeat (a snapshot overlapping the stream): nothing new
  if (r.level != from + 1)
    throw DecodeError("tile record: level " + std::to_string(r.level) + " arrived before level " +
                      std::to_string(from + 1));
  if (restart) {
    // A snapshot restates the tile from level 0: forget what we had so counts stay right.
    for (int k = 0; k <= best; ++k) m_known -= m_refinement.newPixels(tile.width, tile.height, k);
    best = -1;
  }
  if (r.fill()) {
    std::uint8_t value[4];
    toRgba8(r, 0, value);
    for (int y = 0; y < tile.height; ++y)
      for (int x = 0; x < tile.width; ++x) std::memcpy(pixel(b, tile, x, y), value, 4);
    best = std::int8_t(m_refinement.levels - 1);  // every level is known: the tile is complete
    m_known += std::int64_t(tile.width) * tile.height;
    return;
  }
  // The level's new pixels in forEachNewPixel's order, a row at a time: where a row has every
  // pixel (half the rows of the finest level) its RGBA8 pixels are one copy.
  std::size_t n = 0;
  forEachNewRow(m_refinement, tile.height, r.level, [&](int y, int xFirst, int xStep) {
    if (xFirst >= tile.width) return true;
    const int count = (tile.width - xFirst + xStep - 1) / xStep;
    std::uint8_t* dst = pixel(b, tile, xFirst, y);
    if (xStep == 1 && r.format == PixelFormat::Rgba8) {
      std::memcpy(dst, r.pixels.data() + 4 * n, 4 * std::size_t(count));
      n += std::size_t(count);
    } else {
      for (int i = 0; i < count; ++i) toRgba8(r, n++, dst + 4 * std::size_t(i) * std::size_t(xStep));
    }
    return true;
  });
  best = std::int8_t(r.level);
  m_known += std::int64_t(r.pixelCount);
}

std::vector<std::uint8_t> ProgressiveImage::rgba8(Fill fill) const {
  std::vector<std::uint8_t> out(std::size_t(m_width) * std::size_t(m_height) * 4, 0);
  for (int t = 0; t < m_tiles.count(); ++t) tileRgba8(t, fill, out.data());
  return out;
}

void ProgressiveImage::tileRgba8(int t, Fill fill, std::uint8_t* image) const {
  const int tx = t % m_tiles.tilesX(), ty = t / m_tiles.tilesX();
  const TileRect tile = m_tiles.tile(tx, ty);
  const Band& b = m_bands[std::size_t(ty)];
  auto out = [&](int x, int y) { return &image[(std::size_t(tile.y0 + y) * m_width + tile.x0 + x) * 4]; };
  if (b.best.empty()) {  // no record of this row of tiles yet: unknown, zero
    for (int y = 0; y < tile.height; ++y) std::memset(out(0, y), 0, std::size_t(tile.width) * 4);
    return;
  }
  auto known = [&](int x, int y) { return &b.pixels[(std::size_t(y) * m_width + tile.x0 + x) * 4]; };
  const int level = b.best[std::size_t(tx)];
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
