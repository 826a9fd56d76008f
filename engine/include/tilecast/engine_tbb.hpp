/// @file
/// For services that already use oneTBB: run the engine's frames in the service's own arena.
/// This is the one public header that includes a oneTBB header; link `tilecast::engine_tbb`
/// (which brings oneTBB) to use it.
#pragma once

#include <memory>

#include <tbb/task_arena.h>

#include "tilecast/engine.hpp"

namespace tilecast {

/// Like Engine(scene), but frames run in `arena`, which must outlive the engine.
std::unique_ptr<Engine> makeEngine(Scene scene, tbb::task_arena& arena);

}  // namespace tilecast
