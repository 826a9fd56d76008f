// Rendering a whole frame: set-up, the tile-level task, the chosen scheduler, the statistics.
#pragma once

#include <tbb/task_arena.h>

#include "schedule/frame_state.hpp"

namespace tilecast::detail {

// Renders the frame inside `arena` and returns when it is done or cancelled, with the frame's
// stats (it does not mark the frame finished). Throws nothing for a cancelled frame; an
// exception from the sink or the set-up propagates. Derived data (macrocells, blocked copies)
// comes from the volumes' caches.
FrameStats runFrame(FrameState& frame, tbb::task_arena& arena);

}  // namespace tilecast::detail
