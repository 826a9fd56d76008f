#include "tilecast/engine_tbb.hpp"

#include "schedule/engine_core.hpp"

namespace tilecast {

std::unique_ptr<Engine> makeEngine(Scene scene, tbb::task_arena& arena) {
  return EngineCore::wrap(std::make_unique<EngineCore>(std::move(scene), 0, &arena));
}

}  // namespace tilecast
