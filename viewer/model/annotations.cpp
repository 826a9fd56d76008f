#include "annotations.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tilecast::viewer {

namespace {

// The letters for a screen direction: the patient axes it runs along, strongest first (at most
// two, each at least 30 % of the direction), as radiology viewers label the image edges.
std::string edgeLabel(Vec3 screenDir, const PatientAxes& p) {
  struct Part {
    double weight;
    char letter;
  };
  std::vector<Part> parts;
  auto add = [&](Vec3 axis, char pos, char neg) {
    const double c = dot(screenDir, axis);
    if (std::abs(c) >= 0.3) parts.push_back({std::abs(c), c > 0 ? pos : neg});
  };
  add(p.left, 'L', 'R');
  add(p.posterior, 'P', 'A');
  add(p.superior, 'S', 'I');
  std::sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) { return a.weight > b.weight; });
  std::string out;
  for (std::size_t i = 0; i < parts.size() && i < 2; ++i) out += parts[i].letter;
  return out;
}

}  // namespace

PatientAxes patientAxes(const Grid& g) {
  if (g.hasPatientSpace) return {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, false};
  // Grid::upDirection() puts slice 0 at the top: superior is towards lower slices.
  return {normalize(g.direction.column(0)), normalize(g.direction.column(1)), normalize(g.direction.column(2)) * -1.0,
          true};
}

OrientationMarker orientationMarker(const Camera& c, const Grid& grid) {
  const PatientAxes p = patientAxes(grid);
  // The renderer's screen basis (frame_setup.cpp): right = forward × up, up = right × forward.
  const Vec3 forward = normalize(c.lookAt - c.eye);
  const Vec3 right = normalize(cross(forward, c.up));
  const Vec3 up = cross(right, forward);
  OrientationMarker m;
  m.assumed = p.assumed;
  auto axis = [&](Vec3 d, char pos, char neg, std::array<float, 3> rgb) {
    return MarkerAxis{dot(d, right), -dot(d, up), dot(d, forward), pos, neg, rgb};
  };
  // Colours as in 3D Slicer: R/L red, A/P green, S/I blue.
  m.axes = {axis(p.left, 'L', 'R', {0.95f, 0.3f, 0.3f}), axis(p.posterior, 'P', 'A', {0.3f, 0.85f, 0.35f}),
            axis(p.superior, 'S', 'I', {0.35f, 0.55f, 1.0f})};
  // Back to front: the end pointing away from the eye is hidden by the ones in front.
  std::sort(m.axes.begin(), m.axes.end(), [](const MarkerAxis& a, const MarkerAxis& b) {
    return std::abs(a.depth) > std::abs(b.depth);
  });
  m.left = edgeLabel(right * -1.0, p);
  m.right = edgeLabel(right, p);
  m.top = edgeLabel(up, p);
  m.bottom = edgeLabel(up * -1.0, p);
  return m;
}

std::array<float, 3> doseColour(double t) {
  // Blue → cyan → green → yellow → red: the usual dose colour wash.
  t = std::clamp(t, 0.0, 1.0);
  static const std::array<std::array<float, 3>, 5> kStops = {
      {{0.1f, 0.2f, 1.0f}, {0.0f, 0.9f, 1.0f}, {0.1f, 0.9f, 0.2f}, {1.0f, 0.95f, 0.1f}, {1.0f, 0.15f, 0.1f}}};
  const double x = t * 4;
  const std::size_t i = std::min<std::size_t>(3, std::size_t(x));
  const float f = float(x - double(i));
  std::array<float, 3> out{};
  for (std::size_t c = 0; c < 3; ++c) out[c] = kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c]);
  return out;
}

DoseBar doseBar(const DoseDisplay& dose, bool hasDoseField) {
  DoseBar bar;
  bar.active = hasDoseField && dose.enabled;
  bar.title = hasDoseField ? (dose.enabled ? "dose (Gy)" : "dose hidden") : "no dose field";
  for (double pct : dose.isodosePercent) {
    if (pct < 0 || pct > kDoseBarTopPercent) continue;
    char label[48];
    if (dose.prescriptionGy > 0) std::snprintf(label, sizeof label, "%g%% %.1f Gy", pct, dose.prescriptionGy * pct / 100);
    else std::snprintf(label, sizeof label, "%g%%", pct);  // of the dose's maximum
    bar.ticks.push_back({pct / kDoseBarTopPercent, label});
  }
  return bar;
}

AnnotationLayout annotationLayout(int width, int height) {
  AnnotationLayout l;
  const double side = std::min(width, height);
  l.markerRadius = std::max(14.0, 0.07 * side);
  l.markerX = l.markerRadius + 14;
  l.markerY = height - l.markerRadius - 14;
  l.barWidth = std::max(8, int(0.025 * side));
  l.barHeight = std::max(40, int(0.4 * height));
  l.barX = std::max(0, width - l.barWidth - std::max(60, int(0.16 * width)));
  l.barY = (height - l.barHeight) / 2;
  return l;
}

}  // namespace tilecast::viewer
