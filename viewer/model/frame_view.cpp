#include "frame_view.hpp"

#include <algorithm>
#include <cstring>

namespace tilecast::viewer {

using transport::DecodeError;
using transport::Message;

void FrameView::reset() {
  m_image = {};
  m_started = false;
  m_level0Tiles = 0;
}

void FrameView::startFrame(const transport::MessageHeader& h) {
  const bool sameSize = m_image.width() == h.width && m_image.height() == h.height;
  m_image = transport::ProgressiveImage(h.epoch, h.width, h.height, h.refinement);
  m_level0Tiles = 0;
  m_started = true;
  if (!sameSize) {
    m_display.assign(std::size_t(h.width) * h.height * 4, 0);
    m_resized = true;
    m_dirty = {0, h.height};
  }
}

bool FrameView::apply(const Message& m, bool fromSnapshot) {
  if (m_started && m.header.epoch < m_image.epoch()) {
    ++m_stale;
    return false;
  }
  if (!m_started || m.header.epoch > m_image.epoch()) startFrame(m.header);
  m_touched.clear();
  for (const transport::TileRecord& r : m.records) {
    if (!m_image.tiles().contains(r.tileX, r.tileY)) {
      ++m_malformed;
      continue;
    }
    const bool hadLevel0 = m_image.bestLevel(r.tileX, r.tileY) >= 0;
    try {
      m_image.apply(r, fromSnapshot);
    } catch (const DecodeError&) {
      ++m_malformed;  // out of order: the subscriber's snapshot will restate the tile
    }
    if (!hadLevel0 && m_image.bestLevel(r.tileX, r.tileY) >= 0) ++m_level0Tiles;
    if (m_image.bestLevel(r.tileX, r.tileY) >= 0) m_touched.push_back(m_image.tiles().indexOf(r.tileX, r.tileY));
  }
  std::sort(m_touched.begin(), m_touched.end());
  m_touched.erase(std::unique(m_touched.begin(), m_touched.end()), m_touched.end());
  for (int t : m_touched) refreshTile(t);
  return true;
}

void FrameView::refreshTile(int t) {
  const TileRect rect = m_image.tiles().tile(t);
  m_image.tileRgba8(t, m_fill, m_display.data());
  if (m_dirty.empty()) m_dirty = {rect.y0, rect.y0 + rect.height};
  m_dirty.y0 = std::min(m_dirty.y0, rect.y0);
  m_dirty.y1 = std::max(m_dirty.y1, rect.y0 + rect.height);
}

DirtyRows FrameView::takeDirty() {
  DirtyRows d = m_dirty;
  m_dirty = {};
  return d;
}

bool FrameView::takeResized() {
  const bool r = m_resized;
  m_resized = false;
  return r;
}

void FrameView::setFill(transport::Fill fill) {
  if (fill == m_fill) return;
  m_fill = fill;
  if (m_image.width() == 0) return;
  // Tiles the current frame has not reached keep the previous frame's pixels.
  for (int t = 0; t < m_image.tiles().count(); ++t)
    if (m_image.bestLevel(t % m_image.tiles().tilesX(), t / m_image.tiles().tilesX()) >= 0) refreshTile(t);
}

}  // namespace tilecast::viewer
