#include "ui/overlays.hpp"

#include <cmath>
#include <cstdio>

#include <imgui.h>

#include "model/annotations.hpp"
#include "ui/viewer_app.hpp"

namespace tilecast::viewer {

namespace {

ImU32 colour(const std::array<float, 3>& c, float alpha = 1.f) {
  return ImGui::ColorConvertFloat4ToU32(ImVec4(c[0], c[1], c[2], alpha));
}

double number(const nlohmann::json& j, const char* key, double fallback) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

std::string ms(double v) {
  if (v < 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.0f ms", v);
  return b;
}

void drawStatistics(ViewerApp& app, Layout& layout) {
  const double now = app.nowMs();
  const FrameTimes f = app.stats().frame();
  ImGui::SetNextWindowPos(ImVec2(float(layout.viewX + 10), float(layout.viewY + 10)));
  ImGui::SetNextWindowBgAlpha(0.65f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoMove;
  if (ImGui::Begin("Statistics", nullptr, flags)) {
    ImGui::Text("epoch %llu   %.1f %% of pixels%s", (unsigned long long)f.epoch, 100 * app.frame().image().fractionKnown(),
                app.frame().complete() ? "  complete" : "");
    ImGui::Text("first pixel %s   30 %% %s   complete %s", ms(f.firstPixelMs).c_str(), ms(f.pixels30Ms).c_str(),
                ms(f.completeMs).c_str());
    ImGui::Text("previews %.0f /s   messages %.0f /s   %.2f MB/s", app.stats().previewsPerSecond(now),
                app.stats().messagesPerSecond(now), app.stats().bytesPerSecond(now) / 1e6);
    ImGui::Text("compression %.2f : 1   frame %.1f kB", f.compressionRatio(), double(f.wireBytes) / 1e3);
    const nlohmann::json& server = app.serverStats();
    if (server.is_object() && server.value("epoch", std::uint64_t(0)) == f.epoch) {
      ImGui::Text("server: render %s (set-up %s), level 0 %s", ms(number(server, "renderMs", -1)).c_str(),
                  ms(number(server, "setupMs", -1)).c_str(), ms(number(server, "level0Ms", -1)).c_str());
      // null: no probe differed from the finer trace; 0: the settings fixed the step.
      const double psnr = number(server, "predictedPsnrDb", INFINITY);
      char predicted[48];
      if (std::isinf(psnr)) std::snprintf(predicted, sizeof predicted, "as the reference");
      else if (psnr > 0) std::snprintf(predicted, sizeof predicted, "%.0f dB predicted", psnr);
      else std::snprintf(predicted, sizeof predicted, "fixed step");
      ImGui::Text("        step %.3f mm   ERT %.4f   %s", number(server, "stepMm", 0), number(server, "ertAlpha", 1),
                  predicted);
    } else {
      // Until the server's own numbers come (or from a server without frame_stats): what arrived.
      ImGui::Text("server: first to last tile %s", f.completeMs >= 0 && f.firstPixelMs >= 0
                                                        ? ms(f.completeMs - f.firstPixelMs).c_str()
                                                        : "-");
    }
    const DragSummary d = app.stats().lastDrag();
    if (d.previews > 0)
      ImGui::Text("last drag: %.1f fresh previews/s, camera age median %.0f ms", d.previewFps, d.medianCameraAgeMs);
    ImGui::Text("UI frame %.1f ms, upload %.2f ms", app.uiFrameMs(), app.frameUploadMs());
    const ImVec2 p = ImGui::GetWindowPos(), s = ImGui::GetWindowSize();
    layout.overlayX = int(p.x);
    layout.overlayY = int(p.y);
    layout.overlayWidth = int(s.x);
    layout.overlayHeight = int(s.y);
  }
  ImGui::End();
}

void drawMarker(ViewerApp& app, const Layout& layout) {
  if (!app.volume()) return;
  const OrientationMarker m = orientationMarker(cameraFor(app.volume()->grid, app.settings().view), app.volume()->grid);
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  const float r = 38, cx = float(layout.viewX) + r + 22, cy = float(layout.viewY + layout.viewHeight) - r - 22;
  dl->AddCircleFilled(ImVec2(cx, cy), r + 16, IM_COL32(20, 20, 24, 170));
  for (const MarkerAxis& a : m.axes) {
    const ImVec2 pos(cx + float(a.dx) * r, cy + float(a.dy) * r), neg(cx - float(a.dx) * r, cy - float(a.dy) * r);
    dl->AddLine(neg, pos, colour(a.rgb, 0.5f), 2.f);
    dl->AddLine(ImVec2(cx, cy), pos, colour(a.rgb), 3.f);
    const char text[2] = {a.positive, 0}, opposite[2] = {a.negative, 0};
    dl->AddText(ImVec2(pos.x + float(a.dx) * 8 - 4, pos.y + float(a.dy) * 8 - 7), colour(a.rgb), text);
    dl->AddText(ImVec2(neg.x - float(a.dx) * 8 - 4, neg.y - float(a.dy) * 8 - 7), colour(a.rgb, 0.7f), opposite);
  }
  if (m.assumed) dl->AddText(ImVec2(cx - r, cy + r + 2), IM_COL32(200, 200, 200, 200), "stack: axes assumed");
  // The patient directions at the edges of the frame.
  const int fx = layout.frameX, fy = layout.frameY, fw = app.frame().width(), fh = app.frame().height();
  if (fw == 0) return;
  const ImU32 edge = IM_COL32(230, 230, 120, 255);
  dl->AddText(ImVec2(float(fx - 22), float(fy + fh / 2 - 7)), edge, m.left.c_str());
  dl->AddText(ImVec2(float(fx + fw + 8), float(fy + fh / 2 - 7)), edge, m.right.c_str());
  dl->AddText(ImVec2(float(fx + fw / 2 - 6), float(fy - 18)), edge, m.top.c_str());
  dl->AddText(ImVec2(float(fx + fw / 2 - 6), float(fy + fh + 4)), edge, m.bottom.c_str());
}

void drawDoseBar(ViewerApp& app, const Layout& layout) {
  const DoseBar bar = doseBar(app.settings().dose, app.volume() && app.volume()->hasDose());
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  const float w = 14, h = std::min(260.f, float(layout.viewHeight) * 0.45f);
  const float x = float(layout.viewX + layout.viewWidth) - 110, y = float(layout.viewY + layout.viewHeight) / 2 - h / 2;
  const int steps = 32;
  for (int i = 0; i < steps; ++i) {
    const float t0 = float(i) / steps, t1 = float(i + 1) / steps;
    ImU32 c = colour(doseColour(t0), bar.active ? 1.f : 0.25f);
    dl->AddRectFilled(ImVec2(x, y + h * (1 - t1)), ImVec2(x + w, y + h * (1 - t0)), c);
  }
  dl->AddRect(ImVec2(x, y), ImVec2(x + w, y + h), IM_COL32(180, 180, 180, 200));
  dl->AddText(ImVec2(x - 20, y - 20), IM_COL32(210, 210, 210, 255), bar.title.c_str());
  float lastLabelY = 1e9f;
  for (const DoseBarTick& t : bar.ticks) {
    const float ty = y + h * float(1 - t.fraction);
    dl->AddLine(ImVec2(x + w, ty), ImVec2(x + w + 5, ty), IM_COL32(200, 200, 200, 200));
    if (std::abs(ty - lastLabelY) < 14) continue;  // levels closer than a line of text: the first one's label
    lastLabelY = ty;
    dl->AddText(ImVec2(x + w + 7, ty - 7), IM_COL32(200, 200, 200, bar.active ? 255 : 110), t.label.c_str());
  }
}

void drawHelp(const Layout& layout) {
  ImGui::SetNextWindowPos(ImVec2(float(layout.viewX + layout.viewWidth / 2 - 150), float(layout.viewY + 60)));
  if (ImGui::Begin("Keys and mouse", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings)) {
    ImGui::TextUnformatted("left drag      orbit\nmiddle / shift drag  pan\nwheel          zoom\n"
                           "R reset view   S screenshot   T statistics\nTab panel      H this help    Q / Esc quit");
  }
  ImGui::End();
}

}  // namespace

void drawOverlays(ViewerApp& app, Layout& layout) {
  layout.overlayShown = app.settings().showStats;
  if (app.settings().showStats) drawStatistics(app, layout);
  drawMarker(app, layout);
  drawDoseBar(app, layout);
  if (app.settings().showHelp) drawHelp(layout);
}

void drawStatusBanner(ViewerApp& app, const Layout& layout) {
  const std::string text = app.linkConnected() ? app.lastError() : app.linkStatus();
  if (text.empty()) return;
  ImGui::SetNextWindowPos(ImVec2(float(layout.viewX + layout.viewWidth / 2), float(layout.viewY + layout.viewHeight - 40)),
                          ImGuiCond_Always, ImVec2(0.5f, 1.f));
  ImGui::SetNextWindowBgAlpha(0.85f);
  ImGui::PushStyleColor(ImGuiCol_WindowBg, app.linkConnected() ? ImVec4(0.35f, 0.25f, 0.05f, 1) : ImVec4(0.5f, 0.08f, 0.08f, 1));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs;
  if (ImGui::Begin("Status", nullptr, flags)) ImGui::TextUnformatted(text.c_str());
  ImGui::End();
  ImGui::PopStyleColor();
}

}  // namespace tilecast::viewer
