// Empty-space skipping at the finest grain: per cell of voxels (the eight a trilinear sample
// reads), whether the frame's transfer function can make a sample in it visible. Inside the
// macrocells that are not empty, a run of samples tests it before computing values, so the
// samples short of an opaque surface cost a bit test instead of an interpolation.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "setup/tf_table.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::detail {

// The bits as the sample kernels read them: cell (i, j, k) is bit i % 32 of word
// i / 32 + j·rowWords + k·sliceWords.
struct VoxelCellView {
  const std::uint32_t* words = nullptr;
  std::int32_t rowWords = 0, sliceWords = 0;
};

class VoxelCells {
 public:
  // Cell (i, j, k) of the volume, as CellLocator::locate finds it, reads voxels i … i + 1 (i alone
  // on an axis of one voxel), and so on; it is marked visible unless the table is transparent over
  // the whole range of its corners, widened as Macrocells widens a cell's (a sample's float
  // rounding) and read as EmptyCells reads it. A cell with a NaN corner is visible. Only for
  // point-sampled classification (TfTable::entriesRead).
  VoxelCells(const Volume& volume, const TfTable& table);

  bool visible(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::uint32_t w = m_words[std::size_t((i >> 5) + j * m_rowWords + k * m_sliceWords)];
    return (w >> (i & 31)) & 1u;
  }
  VoxelCellView view() const {
    return {m_words.data(), std::int32_t(m_rowWords), std::int32_t(m_sliceWords)};
  }
  // The share of the volume's cells that are not visible.
  double emptyFraction() const { return m_emptyFraction; }
  std::size_t bytes() const { return m_words.size() * sizeof(std::uint32_t); }
  // TfTable::opaquePrefix() of the table the cells were classified with.
  const std::vector<std::uint32_t>& opaquePrefix() const { return m_prefix; }

 private:
  std::int64_t m_rowWords = 0, m_sliceWords = 0;
  std::vector<std::uint32_t> m_words;
  std::vector<std::uint32_t> m_prefix;
  double m_emptyFraction = 0;
};

// When voxel cells are built. They cost a pass over the voxels (about 19 ms for the CT head's
// 7.4 M voxels and 130 ms for 57 M at 2 threads) and save a tenth of a frame or so, so a frame
// whose transfer function is new (dragging it changes it every frame) goes without, and the
// second frame with the same one builds them (SecondAsk). Probes off the image, which ask many
// times within one frame, only take them where they are kept (IfKept).
enum class VoxelCellsWhen { SecondAsk, IfKept, Now };

// The voxel cells of `volume` under `table`, kept with the volume (VolumeCache::derived) like
// emptyCellsOf's: they depend on the table only through where it is transparent and how it maps
// values to entries, not on its step. Null where `when` does not build them yet.
std::shared_ptr<const VoxelCells> voxelCellsOf(const Volume& volume, const TfTable& table,
                                               VoxelCellsWhen when = VoxelCellsWhen::Now);

}  // namespace tilecast::detail
