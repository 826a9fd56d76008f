/// @file
/// One-shot rendering: a whole image of a scene in one call.
#pragma once

#include <cstdint>

#include "tilecast/camera.hpp"
#include "tilecast/image.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

/// What a one-shot render() took.
struct RenderStats {
  double renderMs = 0;
  double setupMs = 0;         ///< of which the set-up; see FrameStats::setupMs
  std::uint64_t rays = 0;     ///< rays that met the volume
  std::uint64_t samples = 0;  ///< volume samples taken (not counting gradient taps)
  int threads = 0;
  int width = 0, height = 0;
};

/// Renders the scene, blocking, on settings.threads threads in tiles of settings.tileSize
/// pixels: the same tile function as a progressive frame, so the same pixels. Throws
/// std::invalid_argument for bad settings or a bad scene (see resolveSettings). Thread-safe: any
/// number of renders may share one scene. The image does not depend on the thread count, bit for
/// bit.
Image render(const Scene& scene, const Camera& camera, const RenderSettings& settings, ImageSize size,
             RenderStats* stats = nullptr);

}  // namespace tilecast
