// Empty-space skipping, per frame: which macrocells the frame's transfer function makes fully
// transparent.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "setup/tf_table.hpp"
#include "volume/macrocells.hpp"

namespace tilecast::detail {

// Per cell of g, its chessboard distance in cells to the nearest cell with empty[c] == 0, capped
// at EmptyCells::kMaxReach (outside the grid counts as empty).
std::vector<std::uint8_t> chessboardReach(const CellGrid& g, const std::vector<std::uint8_t>& empty);

// Per cell of g, how far it may leap: the chessboard distance to the nearest cell of another
// state (capped; outside the grid counts as no state). Every cell less than that many cells from
// c on every axis is then in c's state. With states 1 (empty) and 0: for an empty cell its
// chessboardReach, for any other the distance to the nearest empty cell.
std::vector<std::uint8_t> leapReach(const CellGrid& g, const std::vector<std::uint8_t>& state);

// Per frame: which cells the transfer function makes fully transparent, read off the very table
// the composite loop uses, so a skipped sample is one that would have had opacity exactly 0.
class EmptyCells {
 public:
  // Whether the cells' leap reach (reach()) is wanted: not for pre-integration (segments cross
  // faces between transparent cells), nor where only empty() is asked (an overlay's own cells).
  enum class Reach { Leap, None };
  EmptyCells() = default;
  // `preIntegrated`: the frame classifies segments with PreIntegratedTable, which reads the table
  // at positions computed in double.
  EmptyCells(const Macrocells& cells, const TfTable& table, bool preIntegrated, Reach reach = Reach::Leap);

  bool enabled() const { return !m_state.empty(); }
  // Marks every cell that meets one of `boxes` (voxel coordinates of the grid) as not empty and
  // overlaid, and updates the leap reach: where another field of the scene may be visible.
  void keepVisible(std::span<const Bounds3> boxes);
  // Whether another field may be visible in a cell that is not empty (keepVisible() marked it);
  // elsewhere the primary field alone is.
  bool overlaid(std::int64_t cell) const { return m_state[std::size_t(cell)] == kOverlaid; }
  // The bounding box, in voxel coordinates, of the cells that are not empty (lo = +∞, hi = −∞:
  // none). The last cells of an axis may reach past the volume's cell box.
  Bounds3 visibleBox() const;
  const CellGrid& grid() const { return m_grid; }
  std::int64_t cellAt(float x, float y, float z) const { return m_grid.cellAt(x, y, z); }
  bool empty(std::int64_t cell) const { return m_state[std::size_t(cell)] == kEmpty; }
  // The share of the cells that are empty.
  double emptyFraction() const { return m_state.empty() ? 0.0 : double(m_emptyCount) / double(m_state.size()); }
  // Per cell, leapReach(): every cell less than reach(c) cells from c on every axis is in c's
  // state (empty, visible, or visible and overlaid), so a ray may cross that cube at once,
  // skipping an empty one (space leaping) or taking a non-empty one's samples as one run.
  // Point-sampled classification only (empty for pre-integration and Reach::None).
  static constexpr int kMaxReach = 255;
  const std::uint8_t* reach() const { return m_reach.data(); }
  // Per cell, its reach (1 without one; at most 127), plus 128 where it is empty, with 3 bytes of
  // padding after the last: what packets of rays read (PacketView::leap).
  const std::uint8_t* leapCodes() const { return m_leapCodes.data(); }
  // TfTable::opaquePrefix() of the table the cells were classified with.
  const std::vector<std::uint32_t>& opaquePrefix() const { return m_prefix; }
  // Whether the transfer function is transparent over both cells' ranges and everything between
  // them: then a pre-integrated segment from one cell to the other is transparent too.
  bool emptyTogether(std::int64_t a, std::int64_t b) const {
    const Entries &x = m_entries[std::size_t(a)], &y = m_entries[std::size_t(b)];
    return m_prefix[std::size_t(std::max(x.last, y.last)) + 1] == m_prefix[std::min(x.first, y.first)];
  }

 private:
  struct Entries {
    std::uint16_t first, last;  // the table entries a lookup in the cell can read
  };
  static constexpr std::uint8_t kVisible = 0, kEmpty = 1, kOverlaid = 2;
  CellGrid m_grid;
  std::vector<std::uint8_t> m_state;  // kVisible, kEmpty or kOverlaid
  std::int64_t m_emptyCount = 0;       // of m_state
  std::vector<std::uint8_t> m_reach;
  std::vector<std::uint8_t> m_leapCodes;
  void makeLeapCodes();
  std::vector<Entries> m_entries;
  std::vector<std::uint32_t> m_prefix;  // TfTable::opaquePrefix()
};

// What a classification of cells reads of a table, as a key for VolumeCache::derived: how it maps
// values to entries (lo, scale) and a hash of where it is transparent (opaquePrefix); a hit is to
// be checked against the prefix in full.
std::string transparencyKey(const TfTable& table, const std::vector<std::uint32_t>& prefix);

// The empty cells of `volume`'s macrocells of `cellSize` under `table`, kept with the volume
// (VolumeCache::derived). They depend on the table only through where it is transparent
// (opaquePrefix) and how it maps values to entries (lo, scale), not on its step, so the probes
// of the quality control, each at its own step, and the frames of a moving camera share them.
std::shared_ptr<const EmptyCells> emptyCellsOf(const Volume& volume, int cellSize, const TfTable& table,
                                               bool preIntegrated, EmptyCells::Reach reach = EmptyCells::Reach::Leap);

}  // namespace tilecast::detail
