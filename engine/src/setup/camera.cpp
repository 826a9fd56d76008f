#include "tilecast/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace tilecast {

namespace {
double radians(double deg) { return deg * std::numbers::pi / 180.0; }
}  // namespace

Camera Camera::lookAtCamera(Vec3 eye, Vec3 lookAt, Vec3 up, Projection projection, double fovYDeg) {
  Vec3 forward = lookAt - eye;
  if (!(length(forward) > 0)) throw std::invalid_argument("camera: eye and look-at point coincide");
  if (!(length(cross(normalize(forward), normalize(up))) > 1e-9))
    throw std::invalid_argument("camera: the up vector is parallel to the view direction (or zero)");
  if (!(fovYDeg > 0 && fovYDeg < 180)) throw std::invalid_argument("camera: field of view must be in (0, 180) degrees");
  Camera c;
  c.eye = eye;
  c.lookAt = lookAt;
  c.up = up;
  c.projection = projection;
  c.fovYDeg = fovYDeg;
  c.orthoHeightMm = 2.0 * length(forward) * std::tan(radians(fovYDeg) / 2);
  return c;
}

Camera Camera::orbit(const Grid& grid, double azimuthDeg, double elevationDeg, double zoom,
                     Projection projection, double fovYDeg) {
  if (!(zoom > 0) || !std::isfinite(zoom)) throw std::invalid_argument("camera: zoom must be positive");
  if (!(fovYDeg > 0 && fovYDeg < 180)) throw std::invalid_argument("camera: field of view must be in (0, 180) degrees");
  Vec3 up0 = normalize(grid.upDirection());
  Vec3 view0 = grid.viewDirection();
  view0 = normalize(view0 - up0 * dot(view0, up0));
  double az = radians(azimuthDeg), el = radians(elevationDeg);
  Vec3 viewAz = view0 * std::cos(az) + cross(up0, view0) * std::sin(az);
  // Positive elevation lifts the camera, so it looks down on the volume.
  Vec3 view = viewAz * std::cos(el) - up0 * std::sin(el);
  Vec3 up = up0 * std::cos(el) + viewAz * std::sin(el);

  // The camera stays where the whole bounding sphere fits the field of view; zoom narrows the
  // field instead of moving closer, so it never puts the eye inside the volume.
  double radius = grid.radiusMm();
  double distance = radius / std::sin(radians(fovYDeg) / 2);
  Camera c;
  c.lookAt = grid.centreMm();
  c.eye = c.lookAt - view * distance;
  c.up = up;
  c.projection = projection;
  c.fovYDeg = 2 * std::atan(std::tan(radians(fovYDeg) / 2) / zoom) * 180 / std::numbers::pi;
  c.orthoHeightMm = 2 * radius / zoom;
  return c;
}

}  // namespace tilecast
