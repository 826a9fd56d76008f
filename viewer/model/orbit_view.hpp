// The viewer's camera: an orbit about the volume centre (azimuth, elevation, zoom, as `render
// --azimuth --elevation --zoom`) moved sideways by a pan, with the mouse gestures that change it
// and the set_camera requests that tell the server. The same function builds the camera for the
// viewer and for `render --session`, so a saved view renders offline bit for bit.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "tilecast/camera.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::viewer {

/// A value type. Pan moves the eye and the point looked at together, in mm along the camera's
/// right and up directions.
struct OrbitView {
  double azimuthDeg = 0, elevationDeg = 0, zoom = 1.3;
  double panRightMm = 0, panUpMm = 0;
  bool ortho = false;

  bool panned() const { return panRightMm != 0 || panUpMm != 0; }
  bool operator==(const OrbitView&) const = default;
};

/// Mouse gestures, in window pixels.
inline constexpr double kOrbitDegPerPixel = 0.4;
inline constexpr double kZoomPerWheelStep = 1.1;
inline constexpr double kMinZoom = 0.05, kMaxZoom = 50;

/// Left drag: dx turns about the up axis, dy tilts. Angles wrap to [−180, 180).
OrbitView orbitBy(OrbitView view, double dxPx, double dyPx);
/// Wheel: zoom multiplied by kZoomPerWheelStep per step (negative steps zoom out), clamped.
OrbitView zoomBy(OrbitView view, double wheelSteps);
/// Middle or shift drag: the image follows the pointer; mmPerPixel from mmPerPixel().
OrbitView panBy(OrbitView view, double dxPx, double dyPx, double mmPerPixel);

/// The camera the server renders for `view`: Camera::orbit, then the pan applied as a look-at
/// camera with the orbit's field of view. Throws std::invalid_argument for a zoom ≤ 0.
Camera cameraFor(const Grid& grid, const OrbitView& view);
/// World mm per image pixel at the distance of the point looked at.
double mmPerPixel(const Grid& grid, const OrbitView& view, int imageHeightPx);

/// The set_camera requests that make the server render `view`. Without a pan, one orbit request
/// (the server computes exactly what `render` does). With one, a look-at request; it is preceded
/// by an orbit request when the zoom or projection differ from `previous` (a look-at request
/// keeps the server's field of view, which only an orbit request sets). A pan needs the grid.
std::vector<nlohmann::json> cameraRequests(const Grid* grid, const OrbitView& view, const OrbitView* previous);

/// {"azimuth", "elevation", "zoom", "panMm": [right, up], "ortho"} and back; fromJson throws
/// std::invalid_argument naming the field.
nlohmann::json toJson(const OrbitView& view);
OrbitView orbitViewFromJson(const nlohmann::json& j);

}  // namespace tilecast::viewer
