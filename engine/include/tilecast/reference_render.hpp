/// @file
/// The reference renderer that error measurements compare against.
#pragma once

#include "tilecast/camera.hpp"
#include "tilecast/image.hpp"
#include "tilecast/render_settings.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

/// The reference for error measurements: the same integral in double precision with a step of at
/// most 1/16 of the smallest spacing, the exact transfer function, exact trilinear reconstruction,
/// no early termination, no skipping. Meant for EXR output and `tilecast diff`; slow by design.
struct ReferenceOptions {
  double stepMm = 0;    ///< 0: 1/16 of the smallest spacing (or the settings' step if smaller)
  double ertAlpha = 1;  ///< 1: no early termination
};
/// With options other than the defaults this is the double-precision path at the given step, the
/// "double" side of float-versus-double comparisons, not a reference. Throws
/// std::invalid_argument as render() does (see resolveSettings), or for options out of range.
/// Thread-safe.
Image renderReference(const Scene& scene, const Camera& camera, const RenderSettings& settings, ImageSize size,
                      const ReferenceOptions& options = {});

}  // namespace tilecast
