#include "schedule/ready_heaps.hpp"

#include <algorithm>

namespace tilecast::detail {

namespace {

ReadyItem popTop(std::vector<ReadyItem>& heap) {
  std::pop_heap(heap.begin(), heap.end(), runsAfter);
  const ReadyItem top = heap.back();
  heap.pop_back();
  return top;
}

}  // namespace

void ReadyHeaps::push(int slot, ReadyItem item) {
  Heap& h = m_heaps[std::size_t(slot)];
  std::lock_guard lock(h.mutex);
  h.items.push_back(item);
  std::push_heap(h.items.begin(), h.items.end(), runsAfter);
}

std::optional<ReadyItem> ReadyHeaps::popOwn(int slot) {
  Heap& h = m_heaps[std::size_t(slot)];
  std::lock_guard lock(h.mutex);
  if (h.items.empty()) return std::nullopt;
  return popTop(h.items);
}

std::optional<ReadyItem> ReadyHeaps::steal(int thief) {
  // Find the victim with the best top, then take its top. Between the two another thread may have
  // emptied that heap; then look again (each retry means some thread took an item, so this ends).
  for (int attempt = 0; attempt <= slots(); ++attempt) {
    int victim = -1;
    ReadyItem best;
    for (int s = 0; s < slots(); ++s) {
      if (s == thief) continue;
      Heap& h = m_heaps[std::size_t(s)];
      std::lock_guard lock(h.mutex);
      if (!h.items.empty() && (victim < 0 || runsAfter(best, h.items.front()))) {
        best = h.items.front();
        victim = s;
      }
    }
    if (victim < 0) return std::nullopt;
    Heap& h = m_heaps[std::size_t(victim)];
    std::lock_guard lock(h.mutex);
    if (!h.items.empty()) return popTop(h.items);
  }
  return std::nullopt;
}

bool ReadyHeaps::anyReady() {
  for (Heap& h : m_heaps) {
    std::lock_guard lock(h.mutex);
    if (!h.items.empty()) return true;
  }
  return false;
}

}  // namespace tilecast::detail
