#include "view_stats.hpp"

#include <algorithm>

#include "frame_view.hpp"

namespace tilecast::viewer {

namespace {
// How long previews and acknowledged requests are remembered: longer than any drag we measure.
constexpr double kMemoryMs = 60000;
constexpr std::size_t kMaxEpochsRemembered = 8192;
}  // namespace

void ViewStats::requestAcknowledged(std::uint64_t epoch, double eventMs, double nowMs) {
  EpochTimes& e = m_epochs[epoch];
  e.askedMs = std::max(e.askedMs, eventMs);
  e.ackedMs = std::max(e.ackedMs, nowMs);
  forgetOld(nowMs);
}

void ViewStats::connected(double nowMs) {
  m_connectedMs = nowMs;
  m_frameStarted = false;
  m_firstSinceConnect = true;
  m_shownEpoch = m_level0ShownEpoch = 0;
  m_epochs.clear();  // a restarted server counts its epochs afresh
}

double ViewStats::askedAt(std::uint64_t epoch) const {
  auto it = m_epochs.find(epoch);
  return it == m_epochs.end() ? -1 : it->second.askedMs;
}

void ViewStats::messageApplied(const FrameView& view, std::size_t wireBytes, std::size_t rawBytes, double nowMs) {
  if (!m_frameStarted || view.epoch() != m_frame.epoch) {
    m_firstSinceConnect = !m_frameStarted;
    m_frame = {};
    m_frame.epoch = view.epoch();
    m_frameStarted = true;
    m_frameFirstMessageMs = nowMs;
  }
  EpochTimes& e = m_epochs[view.epoch()];
  if (e.firstMessageMs < 0) e.firstMessageMs = nowMs;
  if (e.level0Ms < 0 && view.level0Complete()) e.level0Ms = nowMs;
  ++m_frame.messages;
  m_frame.wireBytes += wireBytes;
  m_frame.rawBytes += rawBytes;
  if (m_frame.firstPixelMs < 0 && view.image().pixelsKnown() > 0) m_frame.firstPixelMs = nowMs;
  if (m_frame.pixels30Ms < 0 && view.image().fractionKnown() >= 0.3) m_frame.pixels30Ms = nowMs;
  if (m_frame.completeMs < 0 && view.complete()) m_frame.completeMs = nowMs;
  ++m_messages;
  m_bytes += wireBytes;
  m_traffic.emplace_back(nowMs, wireBytes);
  forgetOld(nowMs);
}

FrameTimes ViewStats::frame() const {
  FrameTimes f = m_frame;
  // A frame asked for here counts from the UI event; the first one after connecting from the
  // connection; one another viewer asked for from its first message.
  double base = askedAt(f.epoch);
  if (base < 0) base = m_firstSinceConnect ? std::min(m_connectedMs, m_frameFirstMessageMs) : m_frameFirstMessageMs;
  for (double* t : {&f.firstPixelMs, &f.pixels30Ms, &f.completeMs})
    if (*t >= 0) *t -= base;
  return f;
}

void ViewStats::displayed(const FrameView& view, double nowMs) {
  if (view.width() == 0) return;
  if (view.epoch() != m_shownEpoch) {
    m_shownEpoch = view.epoch();
    ++m_framesShown;
  }
  if (view.level0Complete() && view.epoch() != m_level0ShownEpoch) {
    m_level0ShownEpoch = view.epoch();
    m_previews.push_back({view.epoch(), nowMs});
  }
  forgetOld(nowMs);
}

void ViewStats::forgetOld(double nowMs) {
  while (m_epochs.size() > kMaxEpochsRemembered) m_epochs.erase(m_epochs.begin());
  while (!m_previews.empty() && m_previews.front().shownAtMs < nowMs - kMemoryMs) m_previews.pop_front();
  while (!m_traffic.empty() && m_traffic.front().first < nowMs - 1000) m_traffic.pop_front();
}

void ViewStats::dragStarted(double nowMs) {
  m_dragging = true;
  m_dragStartMs = m_dragEndMs = nowMs;
}

void ViewStats::dragEnded(double nowMs) {
  m_dragging = false;
  m_dragEndMs = nowMs;
}

double ViewStats::previewsPerSecond(double nowMs) const {
  return double(std::count_if(m_previews.begin(), m_previews.end(),
                              [&](const Preview& p) { return p.shownAtMs > nowMs - 1000 && p.shownAtMs <= nowMs; }));
}

double ViewStats::messagesPerSecond(double nowMs) const {
  return double(std::count_if(m_traffic.begin(), m_traffic.end(), [&](auto& t) { return t.first > nowMs - 1000; }));
}

double ViewStats::bytesPerSecond(double nowMs) const {
  double sum = 0;
  for (auto& [at, bytes] : m_traffic)
    if (at > nowMs - 1000) sum += double(bytes);
  return sum;
}

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

DragSummary ViewStats::lastDrag() const {
  DragSummary d;
  const double end = m_dragging ? (m_previews.empty() ? m_dragStartMs : m_previews.back().shownAtMs) : m_dragEndMs;
  d.durationMs = end - m_dragStartMs;
  std::vector<double> ages, replies, firsts, level0s;
  for (const Preview& p : m_previews) {
    if (p.shownAtMs < m_dragStartMs || p.shownAtMs > end) continue;
    ++d.previews;
    auto it = m_epochs.find(p.epoch);
    if (it == m_epochs.end() || it->second.askedMs < 0) continue;  // not a camera of ours: never fresh
    const EpochTimes& t = it->second;
    const double age = p.shownAtMs - t.askedMs;
    ages.push_back(age);
    if (age <= kFreshCameraMs) ++d.freshPreviews;
    if (t.ackedMs >= 0) replies.push_back(t.ackedMs - t.askedMs);
    if (t.firstMessageMs >= 0) firsts.push_back(t.firstMessageMs - t.askedMs);
    if (t.level0Ms >= 0) level0s.push_back(t.level0Ms - t.askedMs);
  }
  if (!ages.empty()) d.maxCameraAgeMs = *std::max_element(ages.begin(), ages.end());
  d.medianCameraAgeMs = median(ages);
  d.medianReplyMs = median(replies);
  d.medianFirstMessageMs = median(firsts);
  d.medianLevel0Ms = median(level0s);
  d.previewFps = d.durationMs > 0 ? d.freshPreviews / (d.durationMs / 1000) : 0;
  return d;
}

}  // namespace tilecast::viewer
