// What the viewer draws over the picture, computed without any GUI so `render --annotate` draws
// the same into a PNG: the orientation marker (the patient's L/R, A/P, S/I axes as the camera
// sees them) and the dose colour bar.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "session.hpp"
#include "tilecast/camera.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::viewer {

/// World directions of the patient's left, posterior and superior. A grid in patient space is
/// LPS; an image stack is taken in the convention its loader documents (columns run to the
/// patient's left, rows to posterior, slice 0 at the top), which `assumed` flags.
struct PatientAxes {
  Vec3 left, posterior, superior;
  bool assumed = false;
};
PatientAxes patientAxes(const Grid& grid);

/// One patient axis on screen: unit direction (x right, y down) of its positive end, the labels
/// of both ends, its colour, and its depth (positive: the positive end points away from the eye).
struct MarkerAxis {
  double dx = 0, dy = 0, depth = 0;
  char positive = 'L', negative = 'R';
  std::array<float, 3> rgb{1, 1, 1};
};

/// The three axes back to front (draw in this order), and the patient directions at the
/// screen's edges, e.g. left "R", right "L", top "S", bottom "I" for a frontal view.
struct OrientationMarker {
  std::array<MarkerAxis, 3> axes;
  std::string left, right, top, bottom;
  bool assumed = false;
};
OrientationMarker orientationMarker(const Camera& camera, const Grid& grid);

/// The dose colour map: 0 (blue) … 1 (red) of the bar's top dose.
std::array<float, 3> doseColour(double fraction);

/// The colour bar: ticks at the isodose levels, the top at kDoseBarTopPercent of prescription.
inline constexpr double kDoseBarTopPercent = 110;
struct DoseBarTick {
  double fraction = 0;  ///< 0 at the bottom, 1 at the top
  std::string label;    ///< "95% 66.5 Gy"
};
struct DoseBar {
  std::vector<DoseBarTick> ticks;
  std::string title;  ///< "dose (Gy)", or why there is none
  bool active = false;
};
/// `hasDoseField`: whether the scene has a dose to show (the server's `fields`); without one the
/// bar says so.
DoseBar doseBar(const DoseDisplay& dose, bool hasDoseField);

/// Where the marker and the bar go in an image of width × height pixels (render --annotate).
struct AnnotationLayout {
  double markerX = 0, markerY = 0, markerRadius = 0;  ///< centre, arm length
  int barX = 0, barY = 0, barWidth = 0, barHeight = 0;
};
AnnotationLayout annotationLayout(int width, int height);

}  // namespace tilecast::viewer
