// The three ways of spreading a frame's tile-levels over the arena's threads.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>

#include "tilecast/frame.hpp"

#include <tbb/task_group.h>

namespace tilecast::detail {

// Renders level `level` of tile `tile` and returns the samples it took, or nothing if the frame
// was cancelled, in which case the tile's finer levels must not run.
using TileLevelTask = std::function<std::optional<std::uint64_t>(int tile, int level)>;

// Each runs inside the frame's arena and returns when every task ran or the frame was cancelled.
// Tile t is rendered in levels 0 .. tileLevels[t] − 1 (1 ≤ tileLevels[t] ≤ levels): an empty
// tile has only its level 0, the fill, and its other levels are never scheduled.
// Every scheduler runs a tile's level k+1 only after its level k returned.
void runLevels(std::span<const int> tileLevels, int levels, const TileLevelTask& task,
               tbb::task_group_context& context);
void runFlowGraph(std::span<const int> tileLevels, int levels, int threads, const TileLevelTask& task,
                  tbb::task_group_context& context);
void runQueues(std::span<const int> tileLevels, int threads, const TileLevelTask& task,
               const std::atomic<bool>& cancelled);

}  // namespace tilecast::detail
