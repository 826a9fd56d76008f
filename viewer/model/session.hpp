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

/// How the dose and the structures are shown: the server's set_params doseStyle, doseTf,
/// isodose, doseOpacity, prescription, surfaceOpacity and structureStyle, as the viewer's panel
/// edits them and sessions keep them (doseParams() makes the request).
struct DoseDisplay {
  bool enabled = true;                ///< false: bands and colour map drawn with opacity 0
  std::string style = "isodose";      ///< doseStyle: isodose, colormap or surfaces
  std::string colourMap = "wash";     ///< doseTf (colormap): wash, hot or red
  std::vector<double> isodosePercent = {50, 80, 95, 100, 107};  ///< ascending
  double opacityPerMm = 0.05;         ///< doseOpacity
  double prescriptionGy = 0;          ///< 0: the dose's maximum
  double surfaceOpacity = 0.3;        ///< isodose surfaces and structures drawn as surfaces
  std::string structureStyle = "surfaces";  ///< or outlines
};

/// A box of the volume, as fractions 0..1 of each voxel axis, sent as six clip planes
/// (cropParams()) so that it follows the volume's own axes.
struct CropBox {
  bool enabled = false;
  Vec3 lo{0, 0, 0}, hi{1, 1, 1};
};

/// The display of a server's dose settings (its histogram reply's params).
DoseDisplay doseDisplayOf(const DoseRendering& d);
/// The set_params fields for `dose` in a scene with (or without) a dose and structures: only
/// those that have a meaning there, so the server accepts them (surfaceOpacity only where
/// something is drawn as a surface; a value sent earlier stays in the server's state, unused).
nlohmann::json doseParams(const DoseDisplay& dose, bool hasDose, bool hasStructures);
/// The set_params field `clip` for `crop` on `grid`: six planes through the box's faces (the
/// faces of constant voxel coordinate), unit normals in world (LPS) millimetres, keeping the
/// inside; none ([]) when it is off.
nlohmann::json cropParams(const CropBox& crop, const Grid& grid);

/// A value type.
struct Session {
  /// 2: DoseDisplay as the server's parameters. A version 1 file loads too: its dose style
  /// "colour-wash" is colormap, its levels are sorted, and its dose opacity (which no server
  /// ever drew with) is dropped.
  static constexpr int kVersion = 2;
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
