// The public functions of tilecast/frame.hpp: scheduler names and request validation.
#include "tilecast/frame.hpp"

#include <stdexcept>
#include <string>

#include "schedule/frame_request.hpp"

namespace tilecast {

const char* toString(Scheduler scheduler) {
  switch (scheduler) {
    case Scheduler::FlowGraph: return "flowgraph";
    case Scheduler::Queues: return "queues";
    case Scheduler::Levels: return "levels";
  }
  return "?";
}

Scheduler parseScheduler(std::string_view name) {
  for (Scheduler s : {Scheduler::FlowGraph, Scheduler::Queues, Scheduler::Levels})
    if (name == toString(s)) return s;
  throw std::invalid_argument("unknown scheduler '" + std::string(name) + "' (known: flowgraph, queues, levels)");
}

void validateRequest(const FrameRequest& request) { detail::resolveRequest(request); }

}  // namespace tilecast
