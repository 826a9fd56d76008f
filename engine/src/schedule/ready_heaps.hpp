// The flow graph's ready tile-levels: one heap per arena slot instead of one queue every thread
// takes from, so taking work is never serialised across threads. The order within a heap is the
// frame's refinement order: the coarsest level first (the whole preview before any sharpening),
// then the largest predicted cost (longest first, so a frame's expensive tiles do not start last
// and leave the other threads idle at its end), then row-major (neighbouring tiles read the same
// voxels). `tilecast simulate` replays the same heaps, so what it models is what runs.
#pragma once

#include <cmath>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

namespace tilecast::detail {

struct ReadyItem {
  int tile = 0, level = 0;
  int costClass = 0;  // predicted cost of this level, in quarter-octaves of the previous level's samples
};

// Level k+1 of a tile traces the same region as level k at more pixels, so its cost follows level
// k's sample count (correlation 0.9995 between levels 3 and 4 on the CT head). Quarter-octave
// classes (19 % apart) keep the order longest-first while tiles of about equal cost stay in
// row-major order; modelled at 63 processors they gave 97.6 %, half-octaves 96.8 % and
// eighth-octaves 97.7 % (BENCHMARKS.md §2).
inline int costClassOf(std::uint64_t previousLevelSamples) {
  return static_cast<int>(4 * std::log2(double(previousLevelSamples) + 1));
}

// True if `a` runs after `b`.
inline bool runsAfter(const ReadyItem& a, const ReadyItem& b) {
  if (a.level != b.level) return a.level > b.level;
  if (a.costClass != b.costClass) return a.costClass < b.costClass;
  return a.tile > b.tile;
}

// Thread safety: every member may be called from any thread; each heap has its own lock, which
// only its owner takes except while a thief looks for work.
class ReadyHeaps {
 public:
  explicit ReadyHeaps(int slots) : m_heaps(std::size_t(slots)) {}
  int slots() const { return int(m_heaps.size()); }

  void push(int slot, ReadyItem item);
  // The best item of `slot`'s own heap.
  std::optional<ReadyItem> popOwn(int slot);
  // The best item at the top of any other heap (coarsest level, then cost, then tile): an idle
  // thread takes the single most urgent item, not a batch, so expensive tiles spread out.
  std::optional<ReadyItem> steal(int thief);
  bool anyReady();

 private:
  struct alignas(64) Heap {
    std::mutex mutex;
    std::vector<ReadyItem> items;
  };
  std::vector<Heap> m_heaps;
};

}  // namespace tilecast::detail
