// For services that already use oneTBB: run the engine's frames in the service's own arena.
// This is the one public header that includes a oneTBB header.
#pragma once

#include <memory>

#include <tbb/task_arena.h>

#include "tilecast/engine.hpp"

namespace tilecast {

// Like Engine(volume), but frames run in `arena`, which must outlive the engine.
std::unique_ptr<Engine> makeEngine(std::shared_ptr<const Volume> volume, tbb::task_arena& arena);

}  // namespace tilecast
