/// @file
/// A frame's state as parameters (parameters.hpp) set it, and the FrameRequest it makes.
///
/// The command line and the render server keep one FrameParameters each: every parsed
/// ParameterSet is applied on top of it (all or nothing), and makeFrameRequest() turns it into the
/// request for a scene. Value types and pure functions: thread-safe as values are.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "tilecast/camera.hpp"
#include "tilecast/frame.hpp"
#include "tilecast/parameters.hpp"
#include "tilecast/scene.hpp"

namespace tilecast {

/// The camera as parameters: an orbit about the volume, or a look-at camera.
struct ViewParameters {
  double azimuthDeg = 0, elevationDeg = 0, zoom = 1.3;
  bool lookAt = false;  ///< eye, lookAtPoint and up place the camera; otherwise the orbit does
  Vec3 eye{0, 0, 0}, lookAtPoint{0, 0, 0};
  Vec3 up{0, 0, 0};  ///< zero: the volume's up direction
  bool ortho = false;
  double fovDeg = 30;
};

/// How the primary field's transfer function is chosen.
struct TransferFunctionChoice {
  enum class Kind {
    Scene,   ///< the scene's own function; the volume's default (auto) if it has none. A huOffset
             ///< given on top of it selects the auto preset.
    Preset,  ///< `preset`, a name or "auto"
    Json,    ///< `json`, a function in the transfer-function JSON format
  };
  Kind kind = Kind::Scene;
  std::string preset;
  std::string json;
  std::string source;     ///< Json: where it came from, for messages
  double huOffset = NAN;  ///< CT presets: the stored value of 0 HU; NaN: guessed from the volume
};

/// Everything the parameters describe about a frame.
struct FrameParameters {
  RenderSettings settings;
  /// Until an iso value is given, the iso value is the middle of the data range.
  bool isoFromData = true;
  ImageSize size{512, 512};
  Refinement refinement{5, 16};
  Scheduler scheduler = Scheduler::FlowGraph;
  VoxelLayout layout = VoxelLayout::Linear;
  int blockSize = 8;
  ViewParameters view;
  TransferFunctionChoice tf;
  /// The names the last applyParameters() took. makeFrameRequest() checks these, and only these,
  /// against the scene (a dose parameter where there is no dose, ...): a value that an earlier
  /// request set and a later one made meaningless (a surface opacity, then structures as outlines)
  /// stays in the state, unused, and fails nothing.
  std::vector<std::string> lastGiven;
};

/// Applies `given` on top of `state` and checks the result: parameters that conflict (an orbit
/// and a look-at camera at once, levels and a tile size that disagree, ...) and parameters given
/// that have no meaning in the resulting mode or configuration (mu in composite, blockSize with
/// the linear layout, ...) are refused. Only the parameters in `given` are checked for meaning,
/// so a server's earlier settings never make a later request fail. Throws ParameterError naming
/// a parameter; `state` is unchanged then.
void applyParameters(const ParameterSet& given, FrameParameters& state);

/// The transfer function a choice makes for a field. Throws ParameterError("tf", ...) or
/// ParameterError("huOffset", ...).
TransferFunction makeTransferFunction(const TransferFunctionChoice& choice, const Field& field);
/// The camera for a volume's grid. Throws ParameterError naming the camera parameter at fault.
Camera makeCamera(const ViewParameters& view, const Grid& grid);
/// The request for `scene` (its primary field gets the chosen transfer function). Throws
/// ParameterError, for a parameter of `parameters.lastGiven` that has no meaning in this scene
/// too; validateRequest() checks the rest (e.g. the smallest step for the volume).
FrameRequest makeFrameRequest(const FrameParameters& parameters, const Scene& scene);

}  // namespace tilecast
