// One-shot rendering: a one-level frame on an arena of its own, assembled into an image.
#include "tilecast/render.hpp"

#include <algorithm>

#include "schedule/frame_request.hpp"
#include "schedule/frame_runner.hpp"
#include "schedule/owned_arena.hpp"
#include "tilecast/image_assembler.hpp"

namespace tilecast {

Image render(const Scene& scene, const Camera& camera, const RenderSettings& settings, ImageSize size,
             RenderStats* stats) {
  // A one-level frame: the same tile-level code as a progressive frame, hence the same pixels.
  FrameRequest request;
  request.scene = scene;
  request.camera = camera;
  request.settings = settings;
  request.size = size;
  request.refinement = {1, std::min(settings.tileSize, 256)};
  request.scheduler = Scheduler::Levels;
  request = detail::resolveRequest(request);

  detail::OwnedArena owned(request.settings.threads);
  auto assembler = std::make_shared<ImageAssembler>(size, request.refinement, request.settings.background);
  FrameState frame(std::move(request), assembler);
  const FrameStats fs = detail::runFrame(frame, owned.arena);
  if (stats) {
    stats->renderMs = frame.msSinceStart();
    stats->setupMs = fs.setupMs;
    stats->rays = fs.rays;
    stats->samples = fs.samples;
    stats->threads = owned.concurrency;
    stats->width = size.width;
    stats->height = size.height;
  }
  return assembler->image();
}

}  // namespace tilecast
