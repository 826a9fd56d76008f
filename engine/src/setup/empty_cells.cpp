#include "setup/empty_cells.hpp"

#include <cmath>

namespace tilecast::detail {

EmptyCells::EmptyCells(const Macrocells& cells, const TfTable& table, bool preIntegrated) : m_grid(cells.grid()) {
  m_prefix = table.opaquePrefix();
  m_empty.assign(std::size_t(cells.cellCount()), 0);
  // A cell with an unknown range reads every entry.
  m_entries.assign(std::size_t(cells.cellCount()), Entries{0, std::uint16_t(TfTable::kEntries)});
  for (std::int64_t c = 0; c < cells.cellCount(); ++c) {
    const float lo = cells.minOf(c), hi = cells.maxOf(c);
    if (!(lo <= hi) || std::isinf(lo) || std::isinf(hi)) continue;
    const TfTable::EntrySpan read = preIntegrated ? table.entriesReadIntegrated(lo, hi) : table.entriesRead(lo, hi);
    TILECAST_DCHECK(0 <= read.first && read.first <= read.last && read.last <= TfTable::kEntries);
    m_entries[std::size_t(c)] = {std::uint16_t(read.first), std::uint16_t(read.last)};
    m_empty[std::size_t(c)] = m_prefix[std::size_t(read.last) + 1] - m_prefix[std::size_t(read.first)] == 0;
  }
}

}  // namespace tilecast::detail
