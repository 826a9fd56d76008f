#include "setup/empty_cells.hpp"

#include <cmath>

namespace tilecast::detail {

EmptyCells::EmptyCells(const Macrocells& cells, const TfTable& table) : m_grid(cells.grid()) {
  m_prefix = table.opaquePrefix();
  m_empty.assign(std::size_t(cells.cellCount()), 0);
  // A cell with an unknown range reads every entry.
  m_entries.assign(std::size_t(cells.cellCount()), Entries{0, std::uint16_t(TfTable::kEntries)});
  for (std::int64_t c = 0; c < cells.cellCount(); ++c) {
    const float lo = cells.minOf(c), hi = cells.maxOf(c);
    if (!(lo <= hi) || std::isinf(lo) || std::isinf(hi)) continue;
    // The lookups of any value in [lo, hi] read entries from index(lo) to index(hi) + 1; one more
    // on each side absorbs float rounding in the index computation.
    const int i0 = std::max(table.indexOf(lo) - 1, 0);
    const int i1 = std::min(table.indexOf(hi) + 2, TfTable::kEntries);
    m_entries[std::size_t(c)] = {std::uint16_t(i0), std::uint16_t(i1)};
    m_empty[std::size_t(c)] = m_prefix[std::size_t(i1) + 1] - m_prefix[std::size_t(i0)] == 0;
  }
}

}  // namespace tilecast::detail
