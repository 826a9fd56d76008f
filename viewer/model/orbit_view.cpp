#include "orbit_view.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace tilecast::viewer {

namespace {

using nlohmann::json;

double wrapDegrees(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w < 0) w += 360.0;
  return w - 180.0;
}

json vec(Vec3 v) { return {v.x, v.y, v.z}; }

// The camera's right and up directions as the renderer derives them (frame_setup.cpp).
void screenAxes(const Camera& c, Vec3& right, Vec3& up) {
  const Vec3 forward = normalize(c.lookAt - c.eye);
  right = normalize(cross(forward, c.up));
  up = cross(right, forward);
}

double number(const json& j, const char* field, double fallback) {
  if (!j.contains(field)) return fallback;
  if (!j[field].is_number() || !std::isfinite(j[field].get<double>()))
    throw std::invalid_argument(std::string("camera: '") + field + "' must be a finite number");
  return j[field].get<double>();
}

}  // namespace

OrbitView orbitBy(OrbitView v, double dxPx, double dyPx) {
  v.azimuthDeg = wrapDegrees(v.azimuthDeg - dxPx * kOrbitDegPerPixel);
  v.elevationDeg = wrapDegrees(v.elevationDeg + dyPx * kOrbitDegPerPixel);
  return v;
}

OrbitView zoomBy(OrbitView v, double steps) {
  v.zoom = std::clamp(v.zoom * std::pow(kZoomPerWheelStep, steps), kMinZoom, kMaxZoom);
  return v;
}

OrbitView panBy(OrbitView v, double dxPx, double dyPx, double mmPerPx) {
  // The content follows the pointer, so the camera moves the other way (screen y grows down).
  v.panRightMm -= dxPx * mmPerPx;
  v.panUpMm += dyPx * mmPerPx;
  return v;
}

Camera cameraFor(const Grid& grid, const OrbitView& v) {
  const Projection p = v.ortho ? Projection::Orthographic : Projection::Perspective;
  Camera orbit = Camera::orbit(grid, v.azimuthDeg, v.elevationDeg, v.zoom, p);
  if (!v.panned()) return orbit;
  Vec3 right, up;
  screenAxes(orbit, right, up);
  const Vec3 shift = right * v.panRightMm + up * v.panUpMm;
  Vec3 eye = orbit.eye + shift;
  if (v.ortho) {
    // A look-at camera's orthographic height follows from its distance: put the eye where that
    // height is the orbit's, so panning does not change the scale (still outside the volume).
    const double distance = orbit.orthoHeightMm / 2 / std::tan(orbit.fovYDeg * std::numbers::pi / 360);
    eye = orbit.lookAt + shift - normalize(orbit.lookAt - orbit.eye) * distance;
  }
  // As the server's look-at request does, given this field of view (cameraRequests sends it).
  return Camera::lookAtCamera(eye, orbit.lookAt + shift, orbit.up, p, orbit.fovYDeg);
}

double mmPerPixel(const Grid& grid, const OrbitView& v, int heightPx) {
  const Camera c = cameraFor(grid, v);
  const double viewHeightMm = c.projection == Projection::Orthographic
                                  ? c.orthoHeightMm
                                  : 2 * length(c.lookAt - c.eye) * std::tan(c.fovYDeg * std::numbers::pi / 360);
  return viewHeightMm / std::max(1, heightPx);
}

std::vector<json> cameraRequests(const Grid* grid, const OrbitView& v, const OrbitView* previous) {
  json orbit = {{"type", "set_camera"}, {"azimuth", v.azimuthDeg}, {"elevation", v.elevationDeg},
                {"zoom", v.zoom}, {"ortho", v.ortho}};
  // The server keeps `fov` from request to request (a pan's look-at request sets the zoomed one),
  // so a perspective orbit restates the orbit's own. (An orthographic orbit takes none: the
  // server refuses it there, where zoom alone sets the view's size.)
  if (!v.ortho) orbit["fov"] = Camera{}.fovYDeg;
  if (!v.panned() || !grid) return {orbit};
  std::vector<json> out;
  if (!previous || previous->zoom != v.zoom || previous->ortho != v.ortho) out.push_back(orbit);
  const Camera c = cameraFor(*grid, v);
  // With its field of view: the orbit's, narrowed by the zoom (perspective), or the one that makes
  // the orthographic view height at the look-at point the orbit's.
  out.push_back({{"type", "set_camera"}, {"eye", vec(c.eye)}, {"lookAt", vec(c.lookAt)}, {"up", vec(c.up)},
                 {"fov", c.fovYDeg}});
  return out;
}

json toJson(const OrbitView& v) {
  return {{"azimuth", v.azimuthDeg}, {"elevation", v.elevationDeg}, {"zoom", v.zoom},
          {"panMm", {v.panRightMm, v.panUpMm}}, {"ortho", v.ortho}};
}

OrbitView orbitViewFromJson(const json& j) {
  if (!j.is_object()) throw std::invalid_argument("camera: expected an object");
  OrbitView v;
  v.azimuthDeg = number(j, "azimuth", v.azimuthDeg);
  v.elevationDeg = number(j, "elevation", v.elevationDeg);
  v.zoom = number(j, "zoom", v.zoom);
  if (!(v.zoom > 0)) throw std::invalid_argument("camera: 'zoom' must be positive");
  if (j.contains("panMm")) {
    const json& p = j["panMm"];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      throw std::invalid_argument("camera: 'panMm' must be [right, up] in mm");
    v.panRightMm = p[0].get<double>();
    v.panUpMm = p[1].get<double>();
  }
  if (j.contains("ortho")) {
    if (!j["ortho"].is_boolean()) throw std::invalid_argument("camera: 'ortho' must be true or false");
    v.ortho = j["ortho"].get<bool>();
  }
  return v;
}

}  // namespace tilecast::viewer
