#include "ui/tf_editor.hpp"

#include <algorithm>
#include <cmath>

#include <imgui.h>

namespace tilecast::viewer {

namespace {

constexpr float kPlotHeight = 130, kStripHeight = 22, kPointRadius = 5;

// Maps values and opacities to the canvas and back.
struct Canvas {
  ImVec2 origin;
  float width;
  ValueRange range;
  float x(double v) const { return origin.x + float((v - range.lo) / std::max(range.hi - range.lo, 1e-12)) * width; }
  float y(double alpha) const { return origin.y + kPlotHeight * float(1 - alpha); }
  double value(float px) const { return range.lo + double((px - origin.x) / width) * (range.hi - range.lo); }
  double alpha(float py) const { return std::clamp(1.0 - double((py - origin.y) / kPlotHeight), 0.0, 1.0); }
};

void drawHistogram(ImDrawList* dl, const Canvas& c, const VolumeInfo& volume) {
  dl->AddRectFilled(c.origin, ImVec2(c.origin.x + c.width, c.origin.y + kPlotHeight), IM_COL32(30, 30, 36, 255));
  const std::uint64_t peak = *std::max_element(volume.counts.begin(), volume.counts.end());
  const float bar = c.width / float(volume.counts.size());
  for (std::size_t b = 0; b < volume.counts.size(); ++b) {
    if (!volume.counts[b] || !peak) continue;
    // Log scale: the air and soft-tissue peaks of CT would flatten everything else.
    const float h = kPlotHeight * float(std::log1p(double(volume.counts[b])) / std::log1p(double(peak)));
    const float x0 = c.origin.x + bar * float(b);
    dl->AddRectFilled(ImVec2(x0, c.origin.y + kPlotHeight - h), ImVec2(x0 + std::max(bar, 1.f), c.origin.y + kPlotHeight),
                      IM_COL32(90, 90, 100, 255));
  }
}

bool editOpacity(ImDrawList* dl, const Canvas& c, EditableTf& tf, TfEditorState& s, bool takesClicks) {
  bool changed = false;
  const ImVec2 mouse = ImGui::GetIO().MousePos;
  for (std::size_t i = 0; i + 1 < tf.opacity.size(); ++i)
    dl->AddLine(ImVec2(c.x(tf.opacity[i].value), c.y(tf.opacity[i].alpha)),
                ImVec2(c.x(tf.opacity[i + 1].value), c.y(tf.opacity[i + 1].alpha)), IM_COL32(240, 240, 240, 255), 2);
  int hovered = -1;
  for (std::size_t i = 0; i < tf.opacity.size(); ++i) {
    const ImVec2 p(c.x(tf.opacity[i].value), c.y(tf.opacity[i].alpha));
    if (std::hypot(mouse.x - p.x, mouse.y - p.y) <= kPointRadius + 3) hovered = int(i);
    dl->AddCircleFilled(p, kPointRadius, hovered == int(i) ? IM_COL32(255, 200, 60, 255) : IM_COL32(255, 255, 255, 255));
  }
  if (takesClicks && ImGui::IsItemHovered()) {
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Left) && hovered >= 0) s.dragOpacity = hovered;
    if (ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) && hovered < 0) {
      s.dragOpacity = int(addOpacityPoint(tf, c.value(mouse.x), c.alpha(mouse.y), c.range));
      changed = true;
    }
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Right) && hovered >= 0) changed |= removeOpacityPoint(tf, std::size_t(hovered));
  }
  if (s.dragOpacity >= 0 && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
    const OpacityPoint before = tf.opacity[std::size_t(s.dragOpacity)];
    moveOpacityPoint(tf, std::size_t(s.dragOpacity), c.value(mouse.x), c.alpha(mouse.y), c.range);
    const OpacityPoint& after = tf.opacity[std::size_t(s.dragOpacity)];
    changed |= after.value != before.value || after.alpha != before.alpha;
  } else {
    s.dragOpacity = -1;
  }
  return changed;
}

bool editColour(ImDrawList* dl, const Canvas& c, EditableTf& tf, TfEditorState& s, float top, bool takesClicks) {
  bool changed = false;
  const TransferFunction built = tf.build();
  const int steps = 64;
  for (int i = 0; i < steps; ++i) {
    const Vec3 rgb = built.colour(c.value(c.origin.x + c.width * float(i) / steps));
    dl->AddRectFilled(ImVec2(c.origin.x + c.width * float(i) / steps, top),
                      ImVec2(c.origin.x + c.width * float(i + 1) / steps, top + kStripHeight),
                      ImGui::ColorConvertFloat4ToU32(ImVec4(float(rgb.x), float(rgb.y), float(rgb.z), 1)));
  }
  const ImVec2 mouse = ImGui::GetIO().MousePos;
  int hovered = -1;
  for (std::size_t i = 0; i < tf.colour.size(); ++i) {
    const float x = c.x(tf.colour[i].value);
    if (std::abs(mouse.x - x) <= 5 && mouse.y >= top && mouse.y <= top + kStripHeight + 8) hovered = int(i);
    const ImU32 edge = int(i) == s.selectedColour ? IM_COL32(255, 200, 60, 255) : IM_COL32(255, 255, 255, 255);
    dl->AddTriangleFilled(ImVec2(x, top + kStripHeight - 6), ImVec2(x - 5, top + kStripHeight + 4),
                          ImVec2(x + 5, top + kStripHeight + 4), edge);
  }
  if (takesClicks && ImGui::IsItemHovered()) {
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Left) && hovered >= 0) s.dragColour = s.selectedColour = hovered;
    if (ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) && hovered < 0) {
      s.selectedColour = int(addColourPoint(tf, c.value(mouse.x), c.range));
      changed = true;
    }
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Right) && hovered >= 0) changed |= removeColourPoint(tf, std::size_t(hovered));
  }
  if (s.dragColour >= 0 && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
    const double before = tf.colour[std::size_t(s.dragColour)].value;
    moveColourPoint(tf, std::size_t(s.dragColour), c.value(mouse.x), c.range);
    changed |= tf.colour[std::size_t(s.dragColour)].value != before;
  } else {
    s.dragColour = -1;
  }
  return changed;
}

}  // namespace

bool tfEditor(EditableTf& tf, const VolumeInfo& volume, TfEditorState& s) {
  if (tf.colour.empty() || tf.opacity.empty() || volume.counts.empty()) return false;
  const float width = ImGui::GetContentRegionAvail().x;
  const ImVec2 origin = ImGui::GetCursorScreenPos();
  // One invisible button over plot and strip gives the editor the mouse (and keeps the panel still).
  ImGui::InvisibleButton("tf-canvas", ImVec2(width, kPlotHeight + kStripHeight + 10));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const Canvas c{origin, width, volume.range};
  // Points beyond the data range (a preset's ends) are drawn clipped to the plot.
  dl->PushClipRect(origin, ImVec2(origin.x + width, origin.y + kPlotHeight + kStripHeight + 10), true);
  drawHistogram(dl, c, volume);
  // Opacity points hold the mouse when it is on the plot, colour points when it is on the strip.
  const bool onStrip = ImGui::GetIO().MousePos.y > origin.y + kPlotHeight;
  bool changed = editOpacity(dl, c, tf, s, !onStrip && s.dragColour < 0);
  changed |= editColour(dl, c, tf, s, origin.y + kPlotHeight + 4, onStrip && s.dragOpacity < 0);
  dl->PopClipRect();
  s.selectedColour = std::clamp(s.selectedColour, 0, int(tf.colour.size()) - 1);
  float rgb[3] = {float(tf.colour[std::size_t(s.selectedColour)].rgb.x), float(tf.colour[std::size_t(s.selectedColour)].rgb.y),
                  float(tf.colour[std::size_t(s.selectedColour)].rgb.z)};
  if (ImGui::ColorEdit3("colour point", rgb)) {
    tf.colour[std::size_t(s.selectedColour)].rgb = {rgb[0], rgb[1], rgb[2]};
    changed = true;
  }
  ImGui::TextDisabled("drag points; double-click adds, right-click removes");
  return changed;
}

}  // namespace tilecast::viewer
