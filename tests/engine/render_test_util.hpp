// Cameras and helpers shared by the render tests.
#pragma once

#include <cmath>
#include <cstring>

#include "tilecast/engine.hpp"
#include "tilecast/tilecast.hpp"

namespace tilecast::test {

// Orthographic camera looking along +z from z = −200 mm with +y up on screen, so that screen
// right is world −x (right = forward × up) and pixel (px, py) sees the world point
// x = −(2(px+½)/W − 1)·h·W/(2H), y = (1 − 2(py+½)/H)·h/2.
inline Camera orthoAlongZ(double heightMm) {
  Camera c = Camera::lookAtCamera({0, 0, -200}, {0, 0, 0}, {0, 1, 0}, Projection::Orthographic);
  c.orthoHeightMm = heightMm;
  return c;
}

inline Vec3 orthoPixelPoint(int px, int py, int w, int h, double heightMm) {
  double u = 2.0 * (px + 0.5) / w - 1.0, v = 1.0 - 2.0 * (py + 0.5) / h;
  return {-u * heightMm * 0.5 * w / h, v * heightMm * 0.5, -200};
}

// A scene of one field holding the caller's volume without owning it: the tests keep their
// volumes on the stack (and mutate them between renders to check the derived-data cache).
inline Scene sceneOf(const Volume& volume, const TransferFunction& tf = {}) {
  return Scene::single(std::shared_ptr<const Volume>(std::shared_ptr<const Volume>(), &volume), tf);
}

// A volume with its range updated, shared as the fields of a scene hold it.
inline std::shared_ptr<const Volume> shared(Volume v) {
  v.updateRange();
  return std::make_shared<const Volume>(std::move(v));
}

// The one-shot renderers on one volume with one transfer function.
inline Image render(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                    const RenderSettings& settings, ImageSize size, RenderStats* stats = nullptr) {
  return tilecast::render(sceneOf(volume, tf), camera, settings, size, stats);
}
inline Image renderReference(const Volume& volume, const TransferFunction& tf, const Camera& camera,
                             const RenderSettings& settings, ImageSize size, const ReferenceOptions& options = {}) {
  return tilecast::renderReference(sceneOf(volume, tf), camera, settings, size, options);
}

// The rotation by `degrees` about `axis` (Rodrigues), for grids with a direction matrix.
inline Mat3 rotation(Vec3 axis, double degrees) {
  const Vec3 u = normalize(axis);
  const double a = degrees * M_PI / 180, c = std::cos(a), s = std::sin(a), t = 1 - c;
  Mat3 m;
  m.m[0][0] = t * u.x * u.x + c, m.m[0][1] = t * u.x * u.y - s * u.z, m.m[0][2] = t * u.x * u.z + s * u.y;
  m.m[1][0] = t * u.x * u.y + s * u.z, m.m[1][1] = t * u.y * u.y + c, m.m[1][2] = t * u.y * u.z - s * u.x;
  m.m[2][0] = t * u.x * u.z - s * u.y, m.m[2][1] = t * u.y * u.z + s * u.x, m.m[2][2] = t * u.z * u.z + c;
  return m;
}

inline TransferFunction constantTf(Vec3 rgb, double alphaPerMm) {
  return TransferFunction({{0, rgb}}, {{0, alphaPerMm}}, 1.0);
}

// A progressive frame of `levels` levels on `engine`, assembled as a viewer would.
inline Image progressiveFrame(Engine& engine, const Scene& scene, const Camera& camera, const RenderSettings& settings,
                              ImageSize size, Scheduler scheduler, int levels = 4) {
  FrameRequest r;
  r.scene = scene;
  r.camera = camera;
  r.settings = settings;
  r.size = size;
  r.refinement = Refinement::fromLevels(levels);
  r.scheduler = scheduler;
  auto sink = std::make_shared<ImageAssembler>(size, r.refinement);
  engine.render(r, sink).wait();
  return sink->image();
}

// Colour and value planes equal bit for bit (NaN payloads included).
inline bool bitEqual(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0 &&
         std::memcmp(a.value.data(), b.value.data(), a.value.size() * sizeof(float)) == 0;
}

}  // namespace tilecast::test
