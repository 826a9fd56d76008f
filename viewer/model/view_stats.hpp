// What the statistics overlay and `stats FILE.json` report: per frame the times to first pixel,
// 30 % and complete, and which epochs had their complete level 0 on screen, how soon after the
// camera that made them; rates of messages and bytes. Times are milliseconds on one monotonic
// clock, passed in by the caller, so the bookkeeping is tested without waiting.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <vector>

namespace tilecast::viewer {

class FrameView;

/// Times of the current frame, from the moment it was asked for (the UI event behind the
/// request that started it, or the connection for a frame nobody here asked for); −1: not yet.
struct FrameTimes {
  std::uint64_t epoch = 0;
  double firstPixelMs = -1, pixels30Ms = -1, completeMs = -1;
  std::uint64_t messages = 0, wireBytes = 0, rawBytes = 0;
  double compressionRatio() const { return wireBytes ? double(rawBytes) / double(wireBytes) : 0; }
};

/// An epoch whose complete level 0 was displayed, and when.
struct Preview {
  std::uint64_t epoch = 0;
  double shownAtMs = 0;
};

/// The last drag: the epochs whose complete level 0 was displayed between its first and last
/// mouse event, and those among them whose camera was at most kFreshCameraMs old. The medians
/// split a preview's camera age into where the time went, each from the UI event: the server's
/// `ok` back, the frame's first message in, its level 0 complete in the model, on screen.
struct DragSummary {
  double durationMs = 0;
  int previews = 0, freshPreviews = 0;
  double previewFps = 0;  ///< fresh previews per second of drag
  double maxCameraAgeMs = 0, medianCameraAgeMs = 0;
  double medianReplyMs = 0, medianFirstMessageMs = 0, medianLevel0Ms = 0;
};

class ViewStats {
 public:
  static constexpr double kFreshCameraMs = 100;

  /// The frame that shows a request this viewer sent (the UI event at eventMs) is `epoch`; the
  /// reply came at nowMs.
  void requestAcknowledged(std::uint64_t epoch, double eventMs, double nowMs);
  /// A (re)connection at nowMs: frames nobody here asked for count from it.
  void connected(double nowMs);
  /// After `view` applied a message of wireBytes standing for rawBytes of pixels.
  void messageApplied(const FrameView& view, std::size_t wireBytes, std::size_t rawBytes, double nowMs);
  /// After the window showed `view` (buffers swapped) at nowMs.
  void displayed(const FrameView& view, double nowMs);
  void dragStarted(double nowMs);
  void dragEnded(double nowMs);

  /// The current frame's times, from when it was asked for (known once the server's `ok` came).
  FrameTimes frame() const;
  /// Distinct epochs whose level 0 was first displayed within the second before nowMs.
  double previewsPerSecond(double nowMs) const;
  double messagesPerSecond(double nowMs) const;
  double bytesPerSecond(double nowMs) const;
  DragSummary lastDrag() const;
  bool dragging() const { return m_dragging; }
  std::uint64_t framesShown() const { return m_framesShown; }
  std::uint64_t messages() const { return m_messages; }
  std::uint64_t bytes() const { return m_bytes; }
  const std::deque<Preview>& previews() const { return m_previews; }

 private:
  struct EpochTimes {
    double askedMs = -1, ackedMs = -1, firstMessageMs = -1, level0Ms = -1;
  };
  double askedAt(std::uint64_t epoch) const;
  void forgetOld(double nowMs);

  std::map<std::uint64_t, EpochTimes> m_epochs;  // asked: the newest UI event each epoch shows
  double m_connectedMs = 0;
  FrameTimes m_frame;  // times absolute (ms on the caller's clock) until frame() converts them
  double m_frameFirstMessageMs = 0;
  bool m_frameStarted = false, m_firstSinceConnect = true;
  std::uint64_t m_shownEpoch = 0, m_level0ShownEpoch = 0;
  std::deque<Preview> m_previews;                   // the last minute's
  std::deque<std::pair<double, std::size_t>> m_traffic;  // (time, bytes) of the last second's messages
  std::uint64_t m_framesShown = 0, m_messages = 0, m_bytes = 0;
  bool m_dragging = false;
  double m_dragStartMs = 0, m_dragEndMs = 0;
};

}  // namespace tilecast::viewer
