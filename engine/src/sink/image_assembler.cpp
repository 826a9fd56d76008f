#include "tilecast/image_assembler.hpp"

#include <algorithm>
#include <atomic>
#include <memory>
#include <stdexcept>

#include "core/check.hpp"

namespace tilecast {

struct ImageAssembler::State {
  Refinement refinement;
  TileGrid tiles;
  Image image;                               // received pixels; the rest is background
  std::unique_ptr<std::atomic<int>[]> best;  // best level per tile, −1 before any
  std::atomic<std::int64_t> pixels{0};
};

ImageAssembler::ImageAssembler(ImageSize size, Refinement refinement, Vec3 background)
    : m_state(std::make_shared<State>()) {
  refinement.validate();
  if (size.width <= 0 || size.height <= 0) throw std::invalid_argument("assembler: image size must be positive");
  State& s = *m_state;
  s.refinement = refinement;
  s.tiles = TileGrid(size.width, size.height, refinement.tileSize);
  s.image = Image(size.width, size.height);
  for (std::size_t i = 0; i < s.image.rgba.size(); i += 4) {
    s.image.rgba[i] = float(background.x);
    s.image.rgba[i + 1] = float(background.y);
    s.image.rgba[i + 2] = float(background.z);
  }
  s.best = std::make_unique<std::atomic<int>[]>(std::size_t(s.tiles.count()));
  for (int i = 0; i < s.tiles.count(); ++i) s.best[i].store(-1);
}

void ImageAssembler::deliver(const TileLevel& t) {
  State& s = *m_state;
  if (t.refinement != s.refinement || !s.tiles.contains(t.tileX, t.tileY) || t.level < 0 ||
      t.level >= s.refinement.levels)
    throw std::invalid_argument("assembler: tile-level does not fit this image");
  const TileRect rect = s.tiles.tile(t.tileX, t.tileY);
  if (t.x0 != rect.x0 || t.y0 != rect.y0 || t.width != rect.width || t.height != rect.height)
    throw std::invalid_argument("assembler: tile-level does not fit this image");
  if (t.fill && (t.level != 0 || t.pixelCount != 1 || t.rgba.size() < 4 || t.value.empty()))
    throw std::invalid_argument("assembler: a fill must be level 0 with one pixel");
  // Tiles are disjoint, so concurrent deliveries never write the same pixel.
  std::int64_t n = 0;
  if (t.fill) {
    for (int ty = 0; ty < rect.height; ++ty)
      for (int tx = 0; tx < rect.width; ++tx) {
        std::copy_n(t.rgba.data(), 4, s.image.pixel(rect.x0 + tx, rect.y0 + ty));
        s.image.valueAt(rect.x0 + tx, rect.y0 + ty) = t.value[0];
      }
    n = std::int64_t(rect.width) * rect.height;
  } else {
    if (t.pixelCount != s.refinement.newPixels(rect.width, rect.height, t.level) ||
        t.rgba.size() < std::size_t(t.pixelCount) * 4 || t.value.size() < std::size_t(t.pixelCount))
      throw std::invalid_argument("assembler: tile-level has the wrong number of pixels");
    forEachNewPixel(s.refinement, rect.width, rect.height, t.level, [&](int tx, int ty) {
      std::copy_n(t.rgba.data() + 4 * n, 4, s.image.pixel(rect.x0 + tx, rect.y0 + ty));
      s.image.valueAt(rect.x0 + tx, rect.y0 + ty) = t.value[std::size_t(n)];
      ++n;
    });
    TILECAST_CHECK_EQ(n, std::int64_t(t.pixelCount));
  }
  // A fill leaves nothing to replicate: the tile is as complete as after its last level.
  const int level = t.fill ? s.refinement.levels - 1 : t.level;
  std::atomic<int>& best = s.best[std::size_t(s.tiles.indexOf(t.tileX, t.tileY))];
  int prev = best.load();
  while (prev < level && !best.compare_exchange_weak(prev, level)) {
  }
  s.pixels.fetch_add(n);
}

Image ImageAssembler::image() const {
  const State& s = *m_state;
  Image out = s.image;
  for (int i = 0; i < s.tiles.count(); ++i) {
    const int level = s.best[std::size_t(i)].load();
    if (level < 0 || level == s.refinement.levels - 1) continue;  // nothing yet, or complete
    const TileRect r = s.tiles.tile(i);
    forEachReplicatedPixel(s.refinement, r.width, r.height, level, [&](int x, int y, int sx, int sy) {
      std::copy_n(s.image.pixel(r.x0 + sx, r.y0 + sy), 4, out.pixel(r.x0 + x, r.y0 + y));
      out.valueAt(r.x0 + x, r.y0 + y) = s.image.valueAt(r.x0 + sx, r.y0 + sy);
    });
  }
  return out;
}

int ImageAssembler::bestLevel(int tileX, int tileY) const {
  const State& s = *m_state;
  if (!s.tiles.contains(tileX, tileY)) return -1;
  return s.best[std::size_t(s.tiles.indexOf(tileX, tileY))].load();
}

std::int64_t ImageAssembler::pixelsReceived() const { return m_state->pixels.load(); }

}  // namespace tilecast
