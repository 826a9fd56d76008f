// ViewerApp's files: sessions and the statistics a script writes.
#include <fstream>

#include "ui/viewer_app.hpp"

namespace tilecast::viewer {

namespace {
using nlohmann::json;
}

void ViewerApp::saveSession(const std::string& file) const {
  Session s;
  s.camera = m_settings.view;
  if (m_settings.tfKnown) s.tf = m_settings.tf;
  s.settings = m_settings.render;
  s.width = m_settings.width;
  s.height = m_settings.height;
  s.dose = m_settings.dose;
  s.crop = m_settings.crop;
  viewer::saveSession(s, file);
}

void ViewerApp::loadSession(const std::string& file, Clock::time_point at) {
  const ValueRange range = m_volume ? m_volume->range : ValueRange{0, 1};
  const Session s = viewer::loadSession(file, range);
  m_settings.dose = s.dose;
  m_settings.crop = s.crop;
  m_settings.render.mode = s.settings.mode;
  m_settings.render.shade = s.settings.shade;
  m_settings.render.lighting = s.settings.lighting;
  m_settings.render.qualityDb = s.settings.qualityDb;
  m_settings.render.stepMm = s.settings.stepMm;
  m_settings.render.isoValue = s.settings.isoValue;
  m_settings.render.preIntegrate = s.settings.preIntegrate;
  const Lighting& l = s.settings.lighting;
  // Only what the session's mode uses: the server refuses a parameter without a meaning in it.
  const BlendMode mode = s.settings.mode;
  json params = {{"mode", toString(mode)}, {"quality", s.settings.qualityDb}, {"step", s.settings.stepMm}};
  if (mode == BlendMode::Composite || mode == BlendMode::Iso) {
    params["shade"] = s.settings.shade;
    params["light"] = {l.ambient, l.diffuse, l.specular, l.shininess};
  }
  if (mode == BlendMode::Iso) params["iso"] = s.settings.isoValue;
  if (mode == BlendMode::Composite) params["preintegrate"] = s.settings.preIntegrate;
  if (s.width > 0 && s.height > 0) params["size"] = {s.width, s.height};
  if (m_volume) {  // the dose's look where the scene has one, and the crop box
    if (mode == BlendMode::Composite) params.update(doseParams(s.dose, m_volume->hasDose(), m_volume->hasStructures()));
    params.update(cropParams(s.crop, m_volume->grid));
  }
  sendParams(params, at);
  if (s.tf) {
    m_settings.tf = *s.tf;
    m_settings.tfKnown = true;
    sendTf(at);
  }
  setView(s.camera, at);
}

void ViewerApp::writeStats(const std::string& file) const {
  const double now = nowMs();
  const FrameTimes f = m_stats.frame();
  const DragSummary d = m_stats.lastDrag();
  json j = {{"preview_fps", d.previewFps},
            {"frames", m_stats.framesShown()},
            {"complete_frames", m_completeFramesShown},
            {"epoch", m_frame.epoch()},
            {"complete", m_frame.complete()},
            {"fraction", m_frame.image().fractionKnown()},
            {"first_pixel_ms", f.firstPixelMs},
            {"pixels30_ms", f.pixels30Ms},
            {"complete_ms", f.completeMs},
            {"bytes", m_stats.bytes()},
            {"messages", m_stats.messages()},
            {"frame_bytes", f.wireBytes},
            {"compression_ratio", f.compressionRatio()},
            {"previews_per_s", m_stats.previewsPerSecond(now)},
            {"drag",
             {{"duration_ms", d.durationMs},
              {"step_mm", m_lastMotionStepMm},
              {"previews", d.previews},
              {"fresh_previews", d.freshPreviews},
              {"max_camera_age_ms", d.maxCameraAgeMs},
              {"median_camera_age_ms", d.medianCameraAgeMs},
              {"median_reply_ms", d.medianReplyMs},
              {"median_first_message_ms", d.medianFirstMessageMs},
              {"median_level0_in_ms", d.medianLevel0Ms},
              {"ui_frames", m_dragUi.frames},
              {"ui_frame_ms_mean", m_dragUi.mean(m_dragUi.sumMs)},
              {"ui_frame_ms_max", m_dragUi.maxMs},
              {"ui_build_ms_mean", m_dragUi.mean(m_dragUi.buildSumMs)},
              {"upload_ms_mean", m_dragUi.mean(m_dragUi.uploadSumMs)},
              {"draw_ms_mean", m_dragUi.mean(m_dragUi.drawSumMs)},
              {"swap_ms_mean", m_dragUi.mean(m_dragUi.swapSumMs)}}},
            {"upload_ms", m_uploadMs},
            {"ui_frame_ms", m_uiFrameMs},
            {"ui_vertices", m_uiVertices},
            {"malformed_records", m_frame.malformedRecords()},
            {"server", m_serverStats},
            {"frame_rect", {m_layout.frameX, m_layout.frameY, m_frame.width(), m_frame.height()}},
            {"overlay_rect", {m_layout.overlayX, m_layout.overlayY, m_layout.overlayWidth, m_layout.overlayHeight}},
            {"overlay_shown", m_layout.overlayShown},
            {"window", {m_layout.viewX + m_layout.viewWidth, m_layout.viewHeight}},
            {"link", m_link.status()}};
  std::ofstream out(file);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("stats: cannot write " + file);
}

}  // namespace tilecast::viewer
