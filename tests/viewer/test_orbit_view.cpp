// The viewer's camera: gestures, the camera the server renders for a view, and the requests
// that tell it; a panned view must be the same camera on both sides.
#include <catch2/catch.hpp>

#include <cmath>

#include "model/gestures.hpp"
#include "model/orbit_view.hpp"
#include "tilecast/phantom.hpp"

using namespace tilecast;
using namespace tilecast::viewer;

namespace {

Grid headGrid() {
  Grid g;
  g.dims = {64, 64, 30};
  g.spacingMm = {1, 1, 2};
  return g;
}

// Where a world point lands on the screen, in units of the view's half height (the renderer's
// frame_setup.cpp basis); only its direction matters for these checks.
std::pair<double, double> project(const Camera& c, Vec3 p) {
  const Vec3 f = normalize(c.lookAt - c.eye), r = normalize(cross(f, c.up)), u = cross(r, f);
  const Vec3 d = p - c.eye;
  return {dot(d, r) / dot(d, f), dot(d, u) / dot(d, f)};
}

}  // namespace

TEST_CASE("a view without pan is exactly the orbit camera render --azimuth --elevation --zoom uses",
          "[viewer][orbit]") {
  const Grid g = headGrid();
  const Camera a = cameraFor(g, OrbitView{30, -15, 2.0});
  const Camera b = Camera::orbit(g, 30, -15, 2.0);
  CHECK(a.eye.x == b.eye.x);
  CHECK(a.eye.z == b.eye.z);
  CHECK(a.fovYDeg == b.fovYDeg);
  const auto requests = cameraRequests(&g, OrbitView{30, -15, 2.0}, nullptr);
  REQUIRE(requests.size() == 1);
  CHECK(requests[0]["azimuth"] == 30.0);
  CHECK(requests[0]["zoom"] == 2.0);
}

TEST_CASE("a pan moves the picture, not the direction of view or the scale", "[viewer][orbit]") {
  const Grid g = headGrid();
  OrbitView v{20, 10, 1.5};
  const Camera before = cameraFor(g, v);
  const double mmPerPx = mmPerPixel(g, v, 400);
  v = panBy(v, 40, 0, mmPerPx);  // 40 pixels to the right
  const Camera after = cameraFor(g, v);
  CHECK(normalize(after.lookAt - after.eye).x == Approx(normalize(before.lookAt - before.eye).x));
  CHECK(after.fovYDeg == before.fovYDeg);
  // The centre of the volume moves right by 40 of the 400 pixels: a tenth of the height, which
  // spans 2 units of project()'s screen coordinates.
  const auto [x, y] = project(after, g.centreMm());
  const double tanHalf = std::tan(after.fovYDeg * M_PI / 360);
  CHECK(x / tanHalf == Approx(40.0 / 200).margin(1e-9));
  CHECK(y == Approx(0).margin(1e-12));
}

TEST_CASE("a panned view's requests: an orbit request for the field of view, then the look-at camera",
          "[viewer][orbit]") {
  const Grid g = headGrid();
  OrbitView v{0, 0, 1.3};
  v.panRightMm = 5;
  auto r = cameraRequests(&g, v, nullptr);
  REQUIRE(r.size() == 2);
  CHECK(r[0].contains("zoom"));
  CHECK(r[1].contains("eye"));
  const Camera c = cameraFor(g, v);
  CHECK(r[1]["lookAt"][0] == c.lookAt.x);
  // The zoom unchanged since the last request: the look-at request alone.
  OrbitView next = v;
  next.panUpMm = 3;
  CHECK(cameraRequests(&g, next, &v).size() == 1);
  next.zoom = 2;
  CHECK(cameraRequests(&g, next, &v).size() == 2);
}

TEST_CASE("an orthographic pan keeps the orbit's view height", "[viewer][orbit]") {
  const Grid g = headGrid();
  OrbitView v{45, 5, 1.7};
  v.ortho = true;
  const double h0 = cameraFor(g, v).orthoHeightMm;
  v.panRightMm = 12;
  CHECK(cameraFor(g, v).orthoHeightMm == Approx(h0).epsilon(1e-12));
}

TEST_CASE("gestures: left drag orbits, middle or shift drag pans, the wheel zooms", "[viewer][orbit][gestures]") {
  Gestures gestures;
  OrbitView v;
  CHECK_FALSE(gestures.move(10, 10, v, 1));  // no button: nothing
  gestures.press(PointerButton::Left, 100, 100, false);
  CHECK(gestures.dragging());
  CHECK(gestures.move(110, 95, v, 1));
  CHECK(v.azimuthDeg == Approx(-10 * kOrbitDegPerPixel));
  CHECK(v.elevationDeg == Approx(-5 * kOrbitDegPerPixel));
  gestures.release(PointerButton::Left);
  CHECK_FALSE(gestures.dragging());
  gestures.press(PointerButton::Left, 0, 0, true);
  CHECK(gestures.move(4, 0, v, 0.5));
  CHECK(v.panRightMm == Approx(-2));
  gestures.release(PointerButton::Left);
  gestures.press(PointerButton::Middle, 0, 0, false);
  CHECK(gestures.move(0, 2, v, 0.5));
  CHECK(v.panUpMm == Approx(1));
  gestures.release(PointerButton::Middle);
  const double zoom = v.zoom;
  CHECK(gestures.wheel(2, v));
  CHECK(v.zoom == Approx(zoom * kZoomPerWheelStep * kZoomPerWheelStep));
  CHECK_FALSE(gestures.wheel(0, v));
}

TEST_CASE("angles wrap and the zoom stays within its limits", "[viewer][orbit]") {
  OrbitView v;
  v = orbitBy(v, -500 / kOrbitDegPerPixel, 0);  // +500 degrees of azimuth
  CHECK(v.azimuthDeg == Approx(140));
  v = zoomBy(v, -1000);
  CHECK(v.zoom == kMinZoom);
}

TEST_CASE("a view survives JSON, and bad fields are named", "[viewer][orbit]") {
  OrbitView v{12.5, -3, 2.25, 1.5, -4, true};
  CHECK(orbitViewFromJson(toJson(v)) == v);
  CHECK_THROWS_WITH(orbitViewFromJson({{"zoom", -1}}), Catch::Contains("zoom"));
  CHECK_THROWS_WITH(orbitViewFromJson({{"panMm", {1}}}), Catch::Contains("panMm"));
}
