// The frame the viewer shows: the progressive image of the newest epoch, and a display buffer in
// which every tile's missing pixels are filled from coarser ones, refreshed tile by tile as
// records arrive so the texture upload can be limited to the rows that changed.
#pragma once

#include <cstdint>
#include <vector>

#include "tilecast/transport/packet.hpp"
#include "tilecast/transport/progressive_image.hpp"

namespace tilecast::viewer {

/// Rows [y0, y1) of the display buffer that changed.
struct DirtyRows {
  int y0 = 0, y1 = 0;
  bool empty() const { return y1 <= y0; }
};

/// Not thread-safe: owned by the UI thread.
class FrameView {
 public:
  explicit FrameView(transport::Fill fill = transport::Fill::Replicate) : m_fill(fill) {}

  /// Applies a decoded message. A message of an older epoch is dropped (returns false); one of a
  /// newer epoch starts a new frame. Until the new frame's tiles arrive, the display keeps the
  /// previous frame's pixels when the size is unchanged, so a turning view never flashes black.
  /// Records that do not fit the frame are counted in malformedRecords(), never thrown.
  bool apply(const transport::Message& message, bool fromSnapshot);
  /// Forgets everything: the next message starts afresh whatever its epoch (a new connection).
  void reset();

  const transport::ProgressiveImage& image() const { return m_image; }
  std::uint64_t epoch() const { return m_image.epoch(); }
  int width() const { return m_image.width(); }
  int height() const { return m_image.height(); }
  /// RGBA8, width() × height(), what the window shows.
  const std::vector<std::uint8_t>& display() const { return m_display; }
  /// The rows changed since the last call; the whole image after a size change.
  DirtyRows takeDirty();
  /// True once after the frame size changed (the texture must be remade).
  bool takeResized();

  /// Tiles of the current frame with at least level 0 (or their fill).
  int tilesWithLevel0() const { return m_level0Tiles; }
  bool level0Complete() const { return m_image.width() > 0 && m_level0Tiles == m_image.tiles().count(); }
  bool complete() const { return m_image.complete(); }
  std::uint64_t malformedRecords() const { return m_malformed; }
  std::uint64_t staleMessages() const { return m_stale; }

  transport::Fill fill() const { return m_fill; }
  /// Changes how missing pixels are filled and redraws every tile.
  void setFill(transport::Fill fill);

 private:
  void startFrame(const transport::MessageHeader& header);
  void refreshTile(int tileIndex);

  transport::Fill m_fill;
  transport::ProgressiveImage m_image;
  std::vector<std::uint8_t> m_display;
  std::vector<int> m_touched;  // tiles of the message being applied (scratch)
  DirtyRows m_dirty;
  bool m_resized = false, m_started = false;
  int m_level0Tiles = 0;
  std::uint64_t m_malformed = 0, m_stale = 0;
};

}  // namespace tilecast::viewer
