// Empty tiles: tiles of a frame whose every pixel is known, before anything is traced, to be what
// a ray that misses the volume produces. Such a tile renders one pixel and travels as a fill.
#pragma once

#include <cstdint>
#include <vector>

#include "setup/frame_setup.hpp"
#include "tilecast/refinement.hpp"

namespace tilecast::detail {

// The part of the volume, in voxel coordinates, that can change a pixel: the whole cell box, or,
// in composite mode with empty-space skipping, the bounding box of the cells that are not fully
// transparent (a ray through transparent cells only skips every sample and ends exactly like a
// miss); within the box of the crop box, outside which nothing is sampled. Empty (lo > hi) when
// no cell is visible.
Bounds3 visibleVoxelBox(const FrameSetup& f);

// Per tile of `tiles` (indexed as TileGrid::indexOf), 1 if no pixel-centre ray of the tile meets
// visibleVoxelBox(f), so that every pixel of the tile equals every other. Conservative: the box is
// grown to cover rounding in the ray set-up and the float sample positions, and a perspective
// camera with part of the box at or behind the eye plane marks no tile empty.
std::vector<std::uint8_t> findEmptyTiles(const FrameSetup& f, const TileGrid& tiles);

}  // namespace tilecast::detail
