#include <algorithm>
#include <atomic>
#include <memory>

#include "tilecast/engine.hpp"

namespace tilecast {

struct ImageAssembler::State {
  ImageSize size;
  Refinement refinement;
  int tilesX = 0, tilesY = 0;
  Image image;                            // received pixels; the rest is background
  std::unique_ptr<std::atomic<int>[]> best;  // best level per tile, −1 before any
  std::atomic<std::int64_t> pixels{0};
};

ImageAssembler::ImageAssembler(ImageSize size, Refinement refinement, Vec3 background)
    : m_state(std::make_shared<State>()) {
  refinement.validate();
  if (size.width <= 0 || size.height <= 0) throw std::invalid_argument("assembler: image size must be positive");
  State& s = *m_state;
  s.size = size;
  s.refinement = refinement;
  s.tilesX = (size.width + refinement.tileSize - 1) / refinement.tileSize;
  s.tilesY = (size.height + refinement.tileSize - 1) / refinement.tileSize;
  s.image = Image(size.width, size.height);
  for (std::size_t i = 0; i < s.image.rgba.size(); i += 4) {
    s.image.rgba[i] = float(background.x);
    s.image.rgba[i + 1] = float(background.y);
    s.image.rgba[i + 2] = float(background.z);
  }
  s.best = std::make_unique<std::atomic<int>[]>(std::size_t(s.tilesX) * s.tilesY);
  for (int i = 0; i < s.tilesX * s.tilesY; ++i) s.best[i].store(-1);
}

void ImageAssembler::deliver(const TileLevel& t) {
  State& s = *m_state;
  const int sz = s.refinement.tileSize;
  if (t.refinement.levels != s.refinement.levels || t.refinement.tileSize != sz || t.tileX < 0 ||
      t.tileY < 0 || t.tileX >= s.tilesX || t.tileY >= s.tilesY || t.level < 0 || t.level >= s.refinement.levels)
    throw std::invalid_argument("assembler: tile-level does not fit this image");
  if (t.fill && (t.level != 0 || t.pixelCount != 1 || t.rgba.size() < 4 || t.value.empty()))
    throw std::invalid_argument("assembler: a fill must be level 0 with one pixel");
  // Tiles are disjoint, so concurrent deliveries never write the same pixel.
  std::int64_t n = 0;
  if (t.fill) {
    for (int ty = 0; ty < t.height; ++ty)
      for (int tx = 0; tx < t.width; ++tx) {
        std::copy_n(t.rgba.data(), 4, s.image.pixel(t.x0 + tx, t.y0 + ty));
        s.image.valueAt(t.x0 + tx, t.y0 + ty) = t.value[0];
      }
    n = std::int64_t(t.width) * t.height;
  } else {
    const int stride = s.refinement.stride(t.level);
    for (int ty = 0; ty < t.height; ty += stride) {
      const bool coarseRow = t.level > 0 && ty % (2 * stride) == 0;
      for (int tx = coarseRow ? stride : 0; tx < t.width; tx += coarseRow ? 2 * stride : stride) {
        if (n >= t.pixelCount) throw std::invalid_argument("assembler: tile-level has too few pixels");
        std::copy_n(t.rgba.data() + 4 * n, 4, s.image.pixel(t.x0 + tx, t.y0 + ty));
        s.image.valueAt(t.x0 + tx, t.y0 + ty) = t.value[std::size_t(n)];
        ++n;
      }
    }
  }
  // A fill leaves nothing to replicate: the tile is as complete as after its last level.
  const int level = t.fill ? s.refinement.levels - 1 : t.level;
  std::atomic<int>& best = s.best[std::size_t(t.tileY) * s.tilesX + t.tileX];
  int prev = best.load();
  while (prev < level && !best.compare_exchange_weak(prev, level)) {
  }
  s.pixels.fetch_add(n);
}

Image ImageAssembler::image() const {
  const State& s = *m_state;
  Image out = s.image;
  const int sz = s.refinement.tileSize;
  for (int ty = 0; ty < s.tilesY; ++ty)
    for (int tx = 0; tx < s.tilesX; ++tx) {
      int level = s.best[std::size_t(ty) * s.tilesX + tx].load();
      if (level < 0 || level == s.refinement.levels - 1) continue;  // nothing yet, or complete
      const int stride = s.refinement.stride(level);
      const int x0 = tx * sz, y0 = ty * sz;
      const int w = std::min(sz, s.size.width - x0), h = std::min(sz, s.size.height - y0);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int sx = x - x % stride, sy = y - y % stride;  // the rendered pixel of this cell
          if (sx == x && sy == y) continue;
          std::copy_n(s.image.pixel(x0 + sx, y0 + sy), 4, out.pixel(x0 + x, y0 + y));
          out.valueAt(x0 + x, y0 + y) = s.image.valueAt(x0 + sx, y0 + sy);
        }
    }
  return out;
}

int ImageAssembler::bestLevel(int tileX, int tileY) const {
  const State& s = *m_state;
  if (tileX < 0 || tileY < 0 || tileX >= s.tilesX || tileY >= s.tilesY) return -1;
  return s.best[std::size_t(tileY) * s.tilesX + tileX].load();
}

std::int64_t ImageAssembler::pixelsReceived() const { return m_state->pixels.load(); }

}  // namespace tilecast
