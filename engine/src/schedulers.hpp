// The three ways of spreading a frame's tile-levels over the arena's threads.
#pragma once

#include <atomic>
#include <functional>

#include "tilecast/engine.hpp"

#include <tbb/task_group.h>

namespace tilecast::detail {

// Renders level `level` of tile `tile`; returns false if the frame was cancelled, in which case
// the tile's finer levels must not run.
using TileLevelTask = std::function<bool(int tile, int level)>;

// Each runs inside the frame's arena and returns when every task ran or the frame was cancelled.
// Every scheduler runs a tile's level k+1 only after its level k returned.
void runLevels(int tiles, int levels, const TileLevelTask& task, tbb::task_group_context& context);
void runFlowGraph(int tiles, int levels, int threads, const TileLevelTask& task, tbb::task_group_context& context);
void runQueues(int tiles, int levels, int threads, const TileLevelTask& task, const std::atomic<bool>& cancelled);

}  // namespace tilecast::detail
