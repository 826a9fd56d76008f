#include "setup/empty_cells.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "volume/volume_cache.hpp"

namespace tilecast::detail {

// The chessboard distance transform of the non-empty cells, by two raster passes over the 13
// neighbours already visited (Rosenfeld & Pfaltz 1966): exact for this metric, since a path of
// steps to any of the 26 neighbours is as long as the largest coordinate difference. The grid is
// padded by a cell of "empty" on every side, so the passes need no bounds checks; in each row the
// twelve neighbours in the rows before are taken first (independent, so the compiler vectorises
// them), then the one before in the row, in order.
std::vector<std::uint8_t> chessboardReach(const CellGrid& g, const std::vector<std::uint8_t>& empty) {
  const std::int64_t nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const std::int64_t px = nx + 2, py = ny + 2, pz = nz + 2, plane = px * py;
  constexpr std::uint8_t kFar = EmptyCells::kMaxReach;
  std::vector<std::uint8_t> d(std::size_t(px * py * pz), kFar);
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i)
        if (!empty[std::size_t(i + nx * (j + ny * k))]) d[std::size_t(i + 1 + px * (j + 1) + plane * (k + 1))] = 0;
  std::vector<std::uint8_t> fromRowsBefore(static_cast<std::size_t>(nx));
  auto pass = [&](std::int64_t dir) {
    const std::int64_t row = dir * px, slab = dir * plane;
    for (std::int64_t kk = 0; kk < nz; ++kk)
      for (std::int64_t jj = 0; jj < ny; ++jj) {
        const std::int64_t k = dir > 0 ? kk + 1 : nz - kk, j = dir > 0 ? jj + 1 : ny - jj;
        std::uint8_t* line = d.data() + px * j + plane * k;  // cell i of the row is line[i + 1]
        for (std::int64_t ii = 0; ii < nx; ++ii) {
          const std::int64_t i = dir > 0 ? ii + 1 : nx - ii;
          const std::uint8_t* p = line + i;
          int m = kFar;
          for (std::int64_t di = -1; di <= 1; ++di) {
            m = std::min({m, int(p[-slab - row + di]), int(p[-slab + di]), int(p[-slab + row + di]), int(p[-row + di])});
          }
          fromRowsBefore[std::size_t(ii)] = std::uint8_t(std::min(m + 1, int(kFar)));
        }
        for (std::int64_t ii = 0; ii < nx; ++ii) {
          const std::int64_t i = dir > 0 ? ii + 1 : nx - ii;
          const int m = std::min({int(line[i]), int(fromRowsBefore[std::size_t(ii)]), int(line[i - dir]) + 1});
          line[i] = std::uint8_t(std::min(m, int(kFar)));
        }
      }
  };
  pass(+1);
  pass(-1);
  std::vector<std::uint8_t> out(empty.size());
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i)
        out[std::size_t(i + nx * (j + ny * k))] = d[std::size_t(i + 1 + px * (j + 1) + plane * (k + 1))];
  return out;
}

std::vector<std::uint8_t> leapReach(const CellGrid& g, const std::vector<std::uint8_t>& state) {
  bool present[256] = {};
  for (std::uint8_t v : state) present[v] = true;
  std::vector<std::uint8_t> reach(state.size(), 0), same(state.size());
  for (int v = 0; v < 256; ++v) {
    if (!present[v]) continue;
    for (std::size_t c = 0; c < state.size(); ++c) same[c] = state[c] == v;
    const std::vector<std::uint8_t> toOther = chessboardReach(g, same);
    for (std::size_t c = 0; c < state.size(); ++c)
      if (state[c] == v) reach[c] = toOther[c];
  }
  return reach;
}

EmptyCells::EmptyCells(const Macrocells& cells, const TfTable& table, bool preIntegrated, Reach reach)
    : m_grid(cells.grid()) {
  m_prefix = table.opaquePrefix();
  m_state.assign(std::size_t(cells.cellCount()), kVisible);
  // A cell with an unknown range reads every entry.
  m_entries.assign(std::size_t(cells.cellCount()), Entries{0, std::uint16_t(TfTable::kEntries)});
  for (std::int64_t c = 0; c < cells.cellCount(); ++c) {
    const float lo = cells.minOf(c), hi = cells.maxOf(c);
    if (!(lo <= hi) || std::isinf(lo) || std::isinf(hi)) continue;
    const TfTable::EntrySpan read = preIntegrated ? table.entriesReadIntegrated(lo, hi) : table.entriesRead(lo, hi);
    TILECAST_DCHECK(0 <= read.first && read.first <= read.last && read.last <= TfTable::kEntries);
    m_entries[std::size_t(c)] = {std::uint16_t(read.first), std::uint16_t(read.last)};
    if (m_prefix[std::size_t(read.last) + 1] == m_prefix[std::size_t(read.first)]) {
      m_state[std::size_t(c)] = kEmpty;
      ++m_emptyCount;
    }
  }
  if (!preIntegrated && reach == Reach::Leap) m_reach = leapReach(m_grid, m_state);
  makeLeapCodes();
}

void EmptyCells::makeLeapCodes() {
  m_leapCodes.assign(m_state.size() + 3, 0);
  for (std::size_t c = 0; c < m_state.size(); ++c)
    m_leapCodes[c] = std::uint8_t((m_reach.empty() ? 1 : std::clamp<int>(m_reach[c], 1, 127)) | (m_state[c] == kEmpty ? 128 : 0));
}

void EmptyCells::keepVisible(std::span<const Bounds3> boxes) {
  bool changed = false;
  for (const Bounds3& box : boxes) {
    if (!(box.lo.x <= box.hi.x && box.lo.y <= box.hi.y && box.lo.z <= box.hi.z)) continue;
    std::int64_t first[3], last[3];
    bool beyond = false;
    for (int a = 0; a < 3; ++a) {
      // Cell c spans [c·size − ½, (c + 1)·size − ½); the box's ends clamp into the grid.
      auto cellOf = [&](double v) {
        return std::int64_t(std::clamp(std::floor((v + 0.5) / m_grid.size), 0.0, double(m_grid.n[a] - 1)));
      };
      first[a] = cellOf(box.lo[a]);
      last[a] = cellOf(box.hi[a]);
      beyond = beyond || box.hi[a] < -0.5 || box.lo[a] >= double(m_grid.n[a] * m_grid.size) - 0.5;
    }
    if (beyond) continue;
    for (std::int64_t k = first[2]; k <= last[2]; ++k)
      for (std::int64_t j = first[1]; j <= last[1]; ++j)
        for (std::int64_t i = first[0]; i <= last[0]; ++i) {
          std::uint8_t& e = m_state[std::size_t(i + m_grid.n[0] * (j + m_grid.n[1] * k))];
          changed |= e != kOverlaid;
          m_emptyCount -= e == kEmpty;
          e = kOverlaid;
        }
  }
  if (changed && !m_reach.empty()) m_reach = leapReach(m_grid, m_state);
  if (changed) makeLeapCodes();
}

std::string transparencyKey(const TfTable& table, const std::vector<std::uint32_t>& prefix) {
  std::uint64_t hash = 0xcbf29ce484222325ull;  // FNV-1a over the prefix
  for (std::uint32_t v : prefix)
    for (int byte = 0; byte < 4; ++byte) hash = (hash ^ ((v >> (8 * byte)) & 0xffu)) * 0x100000001b3ull;
  char key[96];
  std::snprintf(key, sizeof key, "%a %a %016llx", double(table.lo()), double(table.scale()),
                static_cast<unsigned long long>(hash));
  return key;
}

std::shared_ptr<const EmptyCells> emptyCellsOf(const Volume& volume, int cellSize, const TfTable& table,
                                               bool preIntegrated, EmptyCells::Reach reach) {
  const std::vector<std::uint32_t> prefix = table.opaquePrefix();
  const std::string key = "empty cells " + std::to_string(cellSize) + " " + std::to_string(int(preIntegrated)) + " " +
                          std::to_string(int(reach)) + " " + transparencyKey(table, prefix);
  if (auto kept = std::static_pointer_cast<const EmptyCells>(VolumeCache::derived(volume, key));
      kept && kept->opaquePrefix() == prefix)
    return kept;
  auto cells = std::make_shared<const EmptyCells>(*VolumeCache::macrocells(volume, cellSize), table, preIntegrated, reach);
  VolumeCache::keep(volume, key, cells);
  return cells;
}

Bounds3 EmptyCells::visibleBox() const {
  // The range of cell indices along each axis, walked in storage order (no index division).
  std::int64_t lo[3] = {m_grid.n[0], m_grid.n[1], m_grid.n[2]}, hi[3] = {-1, -1, -1};
  std::size_t cell = 0;
  for (std::int64_t k = 0; k < m_grid.n[2]; ++k)
    for (std::int64_t j = 0; j < m_grid.n[1]; ++j)
      for (std::int64_t i = 0; i < m_grid.n[0]; ++i, ++cell) {
        if (m_state[cell] == kEmpty) continue;
        const std::int64_t idx[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], idx[a]);
          hi[a] = std::max(hi[a], idx[a]);
        }
      }
  constexpr double kInf = INFINITY;
  Bounds3 box{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}};
  if (hi[0] < 0) return box;  // no visible cell
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = m_grid.lowerFace(lo[a]);
    box.hi[a] = m_grid.lowerFace(hi[a] + 1);
  }
  return box;
}

}  // namespace tilecast::detail
