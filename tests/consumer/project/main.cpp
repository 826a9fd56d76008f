// Renders a sphere phantom through the installed public API and checks two pixels: the centre
// must show the sphere, a corner must be untouched background. Exit 0 on success.
#include <cstdio>
#include <exception>

#include <tilecast/tilecast.hpp>

int main() {
  try {
    const tilecast::Volume volume = tilecast::makePhantom("sphere", 32);
    const tilecast::ValueRange range = volume.range();
    // A plain white ramp, so the check does not depend on how a preset is tuned.
    const tilecast::TransferFunction tf({{range.lo, {1, 1, 1}}, {range.hi, {1, 1, 1}}},
                                        {{range.lo, 0.0}, {range.hi, 0.5}});
    const tilecast::Camera camera = tilecast::Camera::orbit(volume.grid(), 0, 0, 1);
    const tilecast::RenderSettings settings;  // composite, shaded, black background
    const tilecast::Image image = tilecast::render(volume, tf, camera, settings, {64, 64});

    const float* centre = image.pixel(32, 32);
    const float* corner = image.pixel(0, 0);
    std::printf("centre rgba %.3f %.3f %.3f %.3f, corner rgba %.3f %.3f %.3f %.3f\n", centre[0], centre[1],
                centre[2], centre[3], corner[0], corner[1], corner[2], corner[3]);

    const bool centreLit = centre[3] > 0.f && (centre[0] > 0.f || centre[1] > 0.f || centre[2] > 0.f);
    const bool cornerBackground = corner[0] == 0.f && corner[1] == 0.f && corner[2] == 0.f && corner[3] == 0.f;
    if (!centreLit) std::fprintf(stderr, "tilecast_consumer: the centre pixel should show the sphere\n");
    if (!cornerBackground) std::fprintf(stderr, "tilecast_consumer: the corner pixel should be background\n");
    return centreLit && cornerBackground ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tilecast_consumer: %s\n", e.what());
    return 1;
  }
}
