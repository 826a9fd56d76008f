#include "schedule/frame_request.hpp"

#include <stdexcept>
#include <string>

namespace tilecast::detail {

FrameRequest resolveRequest(const FrameRequest& request) {
  FrameRequest r = request;
  r.settings = resolveSettings(request.settings, request.scene, request.size);
  r.refinement.validate();
  if (r.layout == VoxelLayout::Blocked && (r.blockSize < 2 || r.blockSize > 32))
    throw std::invalid_argument("block size must be in 2..32, got " + std::to_string(r.blockSize));
  return r;
}

}  // namespace tilecast::detail
