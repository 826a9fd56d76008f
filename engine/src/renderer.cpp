#include "tilecast/renderer.hpp"

#include <stdexcept>

#include "frame.hpp"
#include "owned_arena.hpp"
#include "raycast.hpp"

namespace tilecast {

const char* toString(BlendMode mode) {
  switch (mode) {
    case BlendMode::Composite: return "composite";
    case BlendMode::Mip: return "mip";
    case BlendMode::MinIp: return "minip";
    case BlendMode::Average: return "average";
    case BlendMode::Xray: return "xray";
    case BlendMode::Iso: return "iso";
  }
  return "?";
}

BlendMode parseBlendMode(std::string_view name) {
  for (BlendMode m : {BlendMode::Composite, BlendMode::Mip, BlendMode::MinIp, BlendMode::Average, BlendMode::Xray,
                      BlendMode::Iso})
    if (name == toString(m)) return m;
  throw std::invalid_argument("unknown mode '" + std::string(name) +
                              "' (known: composite, mip, minip, average, xray, iso)");
}

Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera, const RenderSettings& settings,
             ImageSize size, RenderStats* stats) {
  if (volume.empty()) throw std::invalid_argument("render: the volume is empty");
  detail::validateSettings(settings, size);
  // A one-level frame: the same tile-level code as a progressive frame, hence the same pixels.
  FrameRequest request;
  request.camera = camera;
  request.transferFunction = tf;
  request.settings = settings;
  request.size = size;
  request.refinement = {1, std::min(settings.tileSize, 256)};
  request.scheduler = Scheduler::Levels;
  detail::validateRequest(request);

  detail::OwnedArena owned(settings.threads);

  auto assembler = std::make_shared<ImageAssembler>(size, request.refinement, settings.background);
  detail::FrameState frame(request, assembler);
  FrameStats fs = detail::runFrame(frame, volume, owned.arena);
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
