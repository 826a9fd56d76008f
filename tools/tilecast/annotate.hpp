// `render --annotate`: the viewer's orientation marker and dose colour bar drawn into an image.
#pragma once

#include "model/session.hpp"
#include "tilecast/camera.hpp"
#include "tilecast/image.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::cli {

/// Draws the marker (bottom left) and the dose bar (right) as viewer/model/annotations computes
/// them for the viewer's window. Text needs a TrueType font (fonts-dejavu-core); without one
/// only the lines and the bar are drawn, and a warning says so.
void annotateImage(Image& image, const Camera& camera, const Grid& grid, const viewer::DoseDisplay& dose);

}  // namespace tilecast::cli
