// A saved view: the camera, the transfer function, how the frame is rendered, and the dose,
// structure and crop settings, as one JSON file the viewer loads again and `tilecast render
// --session` reproduces offline.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "orbit_view.hpp"
#include "tf_model.hpp"
#include "tilecast/render_settings.hpp"

namespace tilecast::viewer {

class SessionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How the dose is shown. Kept in sessions; the viewer does not send these to the server yet (its
/// set_params doseStyle, prescription, isodose, doseOpacity), so the controls are disabled. The
/// dose bar knows from the server's `fields` whether there is a dose at all.
struct DoseDisplay {
  bool enabled = false;
  std::string style = "colour-wash";  ///< or "isodose"
  std::vector<double> isodosePercent = {107, 100, 95, 80, 50, 30};
  double opacity = 0.5;
  double prescriptionGy = 70;
};

/// A box of the volume, as fractions 0..1 of each voxel axis. Not sent to the server yet (its
/// set_params crop, in world millimetres), like DoseDisplay.
struct CropBox {
  bool enabled = false;
  Vec3 lo{0, 0, 0}, hi{1, 1, 1};
};

/// A value type.
struct Session {
  static constexpr int kVersion = 1;
  OrbitView camera;
  std::optional<EditableTf> tf;  ///< empty: whatever the server shows
  RenderSettings settings;       ///< mode, shade, lighting, stepMm, iso, preIntegrate
  int width = 0, height = 0;     ///< 0: the server's (or render's) own size
  DoseDisplay dose;
  CropBox crop;
};

nlohmann::json toJson(const Session& session);
/// Throws SessionError naming the field that is wrong; `range` places a relative TF.
Session sessionFromJson(const nlohmann::json& j, ValueRange range);
/// Throws SessionError naming the file.
void saveSession(const Session& session, const std::filesystem::path& file);
Session loadSession(const std::filesystem::path& file, ValueRange range);

}  // namespace tilecast::viewer
