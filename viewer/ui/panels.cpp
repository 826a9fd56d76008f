#include "ui/panels.hpp"

#include <algorithm>
#include <cmath>

#include <imgui.h>
#include <imgui_stdlib.h>

#include "tilecast/render_settings.hpp"
#include "ui/tf_editor.hpp"
#include "ui/viewer_app.hpp"

namespace tilecast::viewer {

namespace {

using nlohmann::json;

// Controls that wait for server features: shown, so the layout is the final one, but disabled.
constexpr const char* kNoDose = "The server's scene has no dose or structure field (tilecast serve INPUT --dose FILE "
                                "--structures FILE).";
constexpr const char* kCrop = "A box along the volume's own axes, as fractions of each; sent as six clip planes.";
// The slider's span: what resolveSettings() accepts (the server answers anything else with an error).
constexpr float kMinQualityDb = 20, kMaxQualityDb = 80;

void tooltip(const char* text) {
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", text);
}

void connectionSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  ImGui::TextWrapped("%s", app.linkStatus().c_str());
  int role = s.follow ? 1 : 0;
  if (ImGui::RadioButton("drive the camera", &role, 0)) s.follow = false;
  ImGui::SameLine();
  if (ImGui::RadioButton("follow", &role, 1)) s.follow = true;
  tooltip("Follow: show the frames that arrive, whoever asked for them; the mouse sends nothing.");
}

void cameraSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  OrbitView v = s.view;
  float az = float(v.azimuthDeg), el = float(v.elevationDeg), zoom = float(v.zoom);
  bool changed = ImGui::DragFloat("azimuth", &az, 0.5f, -180, 180, "%.1f deg");
  changed |= ImGui::DragFloat("elevation", &el, 0.5f, -180, 180, "%.1f deg");
  changed |= ImGui::DragFloat("zoom", &zoom, 0.01f, float(kMinZoom), float(kMaxZoom), "%.2f");
  changed |= ImGui::Checkbox("orthographic", &v.ortho);
  ImGui::Text("pan %.1f, %.1f mm", v.panRightMm, v.panUpMm);
  ImGui::SameLine();
  if (ImGui::SmallButton("centre")) {
    v.panRightMm = v.panUpMm = 0;
    changed = true;
  }
  if (changed) {
    v.azimuthDeg = az;
    v.elevationDeg = el;
    v.zoom = std::max(zoom, float(kMinZoom));
    app.setView(v, Clock::now());
  }
  if (ImGui::Button("reset view (R)")) app.resetView(Clock::now());
}

void windowLevel(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  const VolumeInfo& volume = *app.volume();
  if (ImGui::BeginCombo("CT window", "presets")) {
    for (const WindowLevel& w : ctWindows())
      if (ImGui::Selectable(w.name.c_str())) {
        s.windowLevelHu = float(w.levelHu);
        s.windowWidthHu = float(w.widthHu);
      }
    ImGui::EndCombo();
  }
  ImGui::DragFloat("level (HU)", &s.windowLevelHu, 2, -1200, 3500, "%.0f");
  ImGui::DragFloat("width (HU)", &s.windowWidthHu, 2, 1, 5000, "%.0f");
  if (ImGui::Button("apply window")) {
    s.tf = windowLevelTf(s.windowLevelHu + volume.huOffset, s.windowWidthHu);
    s.tfKnown = true;
    app.sendTf(Clock::now());
  }
  tooltip("A grey ramp over the window, transparent below it: window/level for volume rendering.");
}

void transferFunctionSection(ViewerApp& app, TfEditorState& editor) {
  ViewerSettings& s = app.settings();
  if (ImGui::BeginCombo("preset", s.tfKnown ? s.tf.name.c_str() : "(server's)")) {
    for (const std::string& name : presetNames())
      if (ImGui::Selectable(name.c_str(), name == s.tf.name)) app.sendPreset(name, Clock::now());
    ImGui::EndCombo();
  }
  if (!app.volume()) {
    ImGui::TextDisabled("no histogram from this server");
    return;
  }
  if (s.tfKnown && tfEditor(s.tf, *app.volume(), editor)) {
    s.tf.name = "edited";
    app.sendTf(Clock::now());
  }
  windowLevel(app);
}

void renderingSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  RenderSettings& r = s.render;
  const auto now = Clock::now();
  static const char* kModes[] = {"composite", "mip", "minip", "average", "xray", "iso"};
  int mode = int(r.mode);
  if (ImGui::Combo("blend mode", &mode, kModes, 6)) {
    r.mode = BlendMode(mode);
    app.sendParams({{"mode", kModes[mode]}}, now);
  }
  if (r.mode == BlendMode::Iso && app.volume()) {
    float iso = float(r.isoValue);
    if (ImGui::SliderFloat("iso value", &iso, float(app.volume()->range.lo), float(app.volume()->range.hi))) {
      r.isoValue = iso;
      app.sendParams({{"iso", iso}}, now);
    }
  }
  // Shading and lighting have a meaning in composite and iso only: the server refuses them elsewhere.
  if (r.mode == BlendMode::Composite || r.mode == BlendMode::Iso) {
    if (ImGui::Checkbox("shading", &r.shade)) app.sendParams({{"shade", r.shade}}, now);
    Lighting& l = r.lighting;
    float light[4] = {float(l.ambient), float(l.diffuse), float(l.specular), float(l.shininess)};
    bool lit = ImGui::SliderFloat("ambient", &light[0], 0, 1);
    lit |= ImGui::SliderFloat("diffuse", &light[1], 0, 1);
    lit |= ImGui::SliderFloat("specular", &light[2], 0, 1);
    lit |= ImGui::SliderFloat("shininess", &light[3], 1, 128, "%.0f");
    if (lit) {
      l = {light[0], light[1], light[2], std::round(light[3])};
      app.sendParams({{"light", {l.ambient, l.diffuse, l.specular, l.shininess}}}, now);
    }
  }
  bool target = r.qualityDb > 0;
  if (ImGui::Checkbox("quality target", &target)) {
    r.qualityDb = target ? s.qualityDb : 0;
    app.sendParams({{"quality", r.qualityDb}}, now);
  }
  tooltip("The server chooses the step and early termination for a PSNR against its reference renderer.\n"
          "Off: half the smallest voxel spacing and early termination at 0.99.");
  if (target) {
    s.qualityDb = float(r.qualityDb);
    if (ImGui::SliderFloat("quality (dB)", &s.qualityDb, kMinQualityDb, kMaxQualityDb, "%.0f")) {
      r.qualityDb = s.qualityDb;
      app.sendParams({{"quality", r.qualityDb}}, now);
    }
  }
  float step = float(r.stepMm);
  if (ImGui::SliderFloat("step (mm)", &step, 0, 4, step == 0 ? (target ? "chosen" : "default") : "%.2f")) {
    r.stepMm = step;
    app.sendParams({{"step", step}}, now);
  }
  tooltip("0: chosen for the quality target, or half the smallest voxel spacing without one.\n"
          "Opacity is per mm, so the step trades accuracy, not the look.");
  if (r.mode == BlendMode::Composite && ImGui::Checkbox("pre-integration", &r.preIntegrate))
    app.sendParams({{"preintegrate", r.preIntegrate}}, now);
}

void imageSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  const auto now = Clock::now();
  if (ImGui::SliderInt("levels", &s.levels, 1, 8)) app.sendParams({{"levels", s.levels}}, now);
  static const char* kTiles[] = {"1", "2", "4", "8", "16", "32", "64", "128"};
  int tileIndex = int(std::log2(std::max(1, s.tileSize)));
  if (ImGui::Combo("tile size", &tileIndex, kTiles, 8)) {
    s.tileSize = 1 << tileIndex;
    app.sendParams({{"tile", s.tileSize}}, now);
  }
  tooltip("Tiles of T pixels refine over log2(T) + 1 levels.");
  // Edited here and sent with "set"; it starts as the size of the frames that arrive.
  if (s.sizeEdit[0] == 0 || s.sizeEdit[1] == 0) s.sizeEdit[0] = s.width, s.sizeEdit[1] = s.height;
  ImGui::InputInt2("size", s.sizeEdit);
  ImGui::SameLine();
  if (ImGui::SmallButton("set")) app.sendParams({{"size", {s.sizeEdit[0], s.sizeEdit[1]}}}, now);
  int fill = app.frame().fill() == transport::Fill::Bilinear ? 1 : 0;
  if (ImGui::RadioButton("replicate", &fill, 0)) app.setFill(transport::Fill::Replicate);
  ImGui::SameLine();
  if (ImGui::RadioButton("bilinear", &fill, 1)) app.setFill(transport::Fill::Bilinear);
  tooltip("How pixels not yet rendered are filled from the coarser ones around them.");
  ImGui::Text("codec %s, pixels %s", s.codec.c_str(), s.format.c_str());
  tooltip("Chosen by `tilecast serve --codec/--format`; the protocol has no request to change them.");
}

void doseSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  DoseDisplay& d = s.dose;
  const bool dose = app.volume() && app.volume()->hasDose();
  const bool structures = app.volume() && app.volume()->hasStructures();
  if (!dose && !structures) {
    ImGui::TextDisabled("no dose or structures");
    tooltip(kNoDose);
    return;
  }
  const auto now = Clock::now();
  bool changed = false;
  if (dose) {
    changed |= ImGui::Checkbox("show dose", &d.enabled);
    static constexpr const char* kStyles[] = {"isodose", "colormap", "surfaces"};
    static constexpr const char* kStyleLabels[] = {"isodose bands", "colour map", "surfaces"};
    int style = d.style == "colormap" ? 1 : d.style == "surfaces" ? 2 : 0;
    for (int i = 0; i < 3; ++i) {
      if (i > 0) ImGui::SameLine();
      if (ImGui::RadioButton(kStyleLabels[i], &style, i)) d.style = kStyles[i], changed = true;
    }
    if (d.style == "colormap") {
      if (ImGui::BeginCombo("colour map", d.colourMap.c_str())) {  // the engine's maps, in its order
        for (const std::string_view m : doseColourMapNames())
          if (ImGui::Selectable(std::string(m).c_str(), d.colourMap == m)) d.colourMap = std::string(m), changed = true;
        ImGui::EndCombo();
      }
    }
    if (d.style != "surfaces") {
      float opacity = float(d.opacityPerMm);
      if (ImGui::SliderFloat("dose opacity /mm", &opacity, 0.001f, 1.f, "%.3f", ImGuiSliderFlags_Logarithmic))
        d.opacityPerMm = opacity, changed = true;
    }
    float rx = float(d.prescriptionGy);
    if (ImGui::DragFloat("prescription (Gy)", &rx, 0.1f, 0, 200, rx > 0 ? "%.1f" : "the maximum")) {
      d.prescriptionGy = std::max(0.f, rx);
      changed = true;
    }
    tooltip("The dose the isodose percentages refer to; 0: the dose's maximum.");
  }
  const bool surfaces = (dose && d.style == "surfaces") || (structures && d.structureStyle == "surfaces");
  if (structures) {
    int outlines = d.structureStyle == "outlines" ? 1 : 0;
    if (ImGui::RadioButton("structure surfaces", &outlines, 0)) d.structureStyle = "surfaces", changed = true;
    ImGui::SameLine();
    if (ImGui::RadioButton("outlines", &outlines, 1)) d.structureStyle = "outlines", changed = true;
  }
  if (surfaces) {
    float a = float(d.surfaceOpacity);
    if (ImGui::SliderFloat("surface opacity", &a, 0, 1)) d.surfaceOpacity = a, changed = true;
  }
  if (changed) app.sendParams(doseParams(d, dose, structures), now);
}

void cropSection(ViewerApp& app) {
  CropBox& c = app.settings().crop;
  if (!app.volume()) {
    ImGui::TextDisabled("no volume yet");
    return;
  }
  bool changed = ImGui::Checkbox("crop", &c.enabled);
  float lo[3] = {float(c.lo.x), float(c.lo.y), float(c.lo.z)}, hi[3] = {float(c.hi.x), float(c.hi.y), float(c.hi.z)};
  ImGui::BeginDisabled(!c.enabled);
  const bool moved = ImGui::SliderFloat3("from", lo, 0, 1) | ImGui::SliderFloat3("to", hi, 0, 1);
  ImGui::EndDisabled();
  if (moved) {
    for (int a = 0; a < 3; ++a) {  // at least 1 % of each axis between the faces
      c.lo[a] = std::clamp(double(lo[a]), 0.0, 0.99);
      c.hi[a] = std::clamp(double(hi[a]), c.lo[a] + 0.01, 1.0);
    }
    changed = true;
  }
  tooltip(kCrop);
  if (changed) app.sendParams(cropParams(c, app.volume()->grid), Clock::now());
}

void sessionSection(ViewerApp& app) {
  ViewerSettings& s = app.settings();
  ImGui::InputText("file", &s.sessionPath);
  try {
    if (ImGui::Button("save session")) app.saveSession(s.sessionPath);
    ImGui::SameLine();
    if (ImGui::Button("load session")) app.loadSession(s.sessionPath, Clock::now());
  } catch (const std::exception& e) {
    app.showError(e.what());
  }
  tooltip("Camera, transfer function, rendering, dose and crop; `tilecast render INPUT --session FILE` "
          "renders the same view offline.");
  if (ImGui::Button("screenshot (S)")) app.screenshot("tilecast-screenshot.png");
}

}  // namespace

void drawControlPanel(ViewerApp& app, int widthPx) {
  static TfEditorState editor;
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(float(widthPx), io.DisplaySize.y));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoTitleBar;
  if (ImGui::Begin("Tilecast", nullptr, flags)) {
    ImGui::PushItemWidth(-130);
    if (ImGui::CollapsingHeader("Server", ImGuiTreeNodeFlags_DefaultOpen)) connectionSection(app);
    if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) cameraSection(app);
    if (ImGui::CollapsingHeader("Transfer function", ImGuiTreeNodeFlags_DefaultOpen)) transferFunctionSection(app, editor);
    if (ImGui::CollapsingHeader("Rendering")) renderingSection(app);
    if (ImGui::CollapsingHeader("Levels, tiles, codec")) imageSection(app);
    if (ImGui::CollapsingHeader("Dose and structures")) doseSection(app);
    if (ImGui::CollapsingHeader("Crop")) cropSection(app);
    if (ImGui::CollapsingHeader("Session", ImGuiTreeNodeFlags_DefaultOpen)) sessionSection(app);
    ImGui::Checkbox("statistics (T)", &app.settings().showStats);
    ImGui::SameLine();
    ImGui::Checkbox("help (H)", &app.settings().showHelp);
    ImGui::PopItemWidth();
  }
  ImGui::End();
}

}  // namespace tilecast::viewer
