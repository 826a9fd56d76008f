// The orientation marker and the dose colour bar, as the window and render --annotate draw them.
#include <catch2/catch.hpp>

#include "model/annotations.hpp"

using namespace tilecast;
using namespace tilecast::viewer;

namespace {

Grid patientGrid() {
  Grid g;
  g.dims = {10, 10, 10};
  g.hasPatientSpace = true;
  return g;
}

const MarkerAxis& axis(const OrientationMarker& m, char positive) {
  for (const MarkerAxis& a : m.axes)
    if (a.positive == positive) return a;
  FAIL("no axis " << positive);
  return m.axes[0];
}

}  // namespace

TEST_CASE("from the front the patient's left is on the screen's right and superior is up", "[viewer][annotations]") {
  const Grid g = patientGrid();
  const OrientationMarker m = orientationMarker(Camera::orbit(g, 0, 0, 1), g);
  CHECK(m.left == "R");
  CHECK(m.right == "L");
  CHECK(m.top == "S");
  CHECK(m.bottom == "I");
  CHECK_FALSE(m.assumed);
  CHECK(axis(m, 'L').dx == Approx(1));
  CHECK(axis(m, 'S').dy == Approx(-1));
  CHECK(axis(m, 'P').depth == Approx(1));  // posterior points away from the eye
  CHECK(std::abs(m.axes[0].depth) >= std::abs(m.axes[2].depth));  // drawn back to front
}

TEST_CASE("turned 90 degrees about the up axis, the edges show the sagittal directions", "[viewer][annotations]") {
  const Grid g = patientGrid();
  const OrientationMarker m = orientationMarker(Camera::orbit(g, 90, 0, 1), g);
  CHECK(m.top == "S");
  CHECK((m.left + m.right == "AP" || m.left + m.right == "PA"));
  const OrientationMarker oblique = orientationMarker(Camera::orbit(g, 45, 0, 1), g);
  CHECK(oblique.right.size() == 2);  // halfway between two axes: both letters
}

TEST_CASE("an image stack is labelled in its documented convention and says so", "[viewer][annotations]") {
  Grid g;
  g.dims = {10, 10, 10};
  const PatientAxes p = patientAxes(g);
  CHECK(p.assumed);
  CHECK(p.superior.z == -1);  // slice 0 is at the top
  const OrientationMarker m = orientationMarker(Camera::orbit(g, 0, 0, 1), g);
  CHECK(m.top == "S");
  CHECK(m.assumed);
}

TEST_CASE("the dose bar labels its isodose levels in Gy and says when there is no dose", "[viewer][annotations]") {
  DoseDisplay dose;
  dose.prescriptionGy = 60;
  dose.isodosePercent = {100, 50, 200};
  const DoseBar none = doseBar(dose, false);
  CHECK_FALSE(none.active);
  CHECK(none.title == "no dose field");
  REQUIRE(none.ticks.size() == 2);  // 200 % is above the bar's top
  CHECK(none.ticks[0].label == "100% 60.0 Gy");
  CHECK(none.ticks[0].fraction == Approx(100 / kDoseBarTopPercent));
  dose.enabled = true;
  CHECK(doseBar(dose, true).active);
  CHECK(doseColour(0)[2] > doseColour(0)[0]);  // blue at the bottom
  CHECK(doseColour(1)[0] > doseColour(1)[2]);  // red at the top
}

TEST_CASE("annotations fit inside small and large images", "[viewer][annotations]") {
  for (auto [w, h] : {std::pair{64, 48}, std::pair{512, 512}, std::pair{1920, 1080}}) {
    const AnnotationLayout l = annotationLayout(w, h);
    CHECK(l.markerX - l.markerRadius >= 0);
    CHECK(l.markerY + l.markerRadius <= h);
    CHECK(l.barY >= 0);
    CHECK(l.barY + l.barHeight <= h);
    CHECK(l.barX >= 0);
    CHECK(l.barX + l.barWidth <= w);
  }
}
