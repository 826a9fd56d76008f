/// @file
/// Cameras in world space (mm).
#pragma once

#include "tilecast/geometry.hpp"
#include "tilecast/volume.hpp"

namespace tilecast {

/// How a camera maps the world onto the image plane.
enum class Projection { Perspective, Orthographic };

/// A pinhole or orthographic camera in world space (mm). A value type.
struct Camera {
  Vec3 eye{0, 0, -500};
  Vec3 lookAt{0, 0, 0};
  Vec3 up{0, 1, 0};
  Projection projection = Projection::Perspective;
  double fovYDeg = 30.0;       ///< perspective: full vertical field of view
  double orthoHeightMm = 256;  ///< orthographic: height of the view in world units

  /// Look-at camera. Throws std::invalid_argument when eye == lookAt or up is parallel to the view.
  static Camera lookAtCamera(Vec3 eye, Vec3 lookAt, Vec3 up, Projection projection = Projection::Perspective,
                             double fovYDeg = 30.0);

  /// Orbit about the volume centre. Azimuth turns about the grid's up direction, elevation tilts
  /// towards it (both degrees; 0, 0 is the grid's default view). zoom 1 frames the whole volume;
  /// 2 makes it twice as large on screen.
  static Camera orbit(const Grid& grid, double azimuthDeg, double elevationDeg, double zoom = 1.0,
                      Projection projection = Projection::Perspective, double fovYDeg = 30.0);
};

}  // namespace tilecast
