// Checking a frame request once, where it enters the engine.
#pragma once

#include "tilecast/frame.hpp"

namespace tilecast::detail {

// The request with its settings resolved (resolveSettings) and everything else checked; throws
// std::invalid_argument naming what is wrong. What validateRequest() checks, and what the
// renderers then take as given.
FrameRequest resolveRequest(const FrameRequest& request);

}  // namespace tilecast::detail
