// The transfer function as the editor changes it: colour and opacity control points kept sorted,
// the presets and CT window/level ramps it starts from, and the JSON that goes to the server in
// set_transfer_function and into sessions.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tilecast/transfer_function.hpp"

namespace tilecast::viewer {

/// A value type; values are in the volume's stored units.
struct EditableTf {
  std::string name;
  double unitLengthMm = 1;
  std::vector<ColourPoint> colour;
  std::vector<OpacityPoint> opacity;

  static EditableTf from(const TransferFunction& tf);
  /// Throws TransferFunctionError if the points do not make a transfer function.
  TransferFunction build() const;
  /// transferFunctionJson of build(): what set_transfer_function's `tf` and sessions hold.
  nlohmann::json toJson() const;
  /// Throws TransferFunctionError naming the field.
  static EditableTf fromJson(const nlohmann::json& j, ValueRange range);
};

/// Editing keeps each list sorted: a moved point stays between its neighbours, values are clamped
/// to `range`, alpha and colour to [0, 1]. Removing never leaves a list empty.
void moveOpacityPoint(EditableTf& tf, std::size_t i, double value, double alpha, ValueRange range);
std::size_t addOpacityPoint(EditableTf& tf, double value, double alpha, ValueRange range);
bool removeOpacityPoint(EditableTf& tf, std::size_t i);
void moveColourPoint(EditableTf& tf, std::size_t i, double value, ValueRange range);
/// A new colour point takes the function's colour at its value.
std::size_t addColourPoint(EditableTf& tf, double value, ValueRange range);
bool removeColourPoint(EditableTf& tf, std::size_t i);

/// A CT window in Hounsfield units.
struct WindowLevel {
  std::string name;
  double levelHu = 40, widthHu = 400;
};
/// Brain, soft tissue, lung and bone, the windows radiologists read CT with.
const std::vector<WindowLevel>& ctWindows();
/// A grey ramp over [level − width/2, level + width/2] (stored units): black and transparent
/// below, white and `maxAlpha` above; what a window/level setting means for volume rendering.
EditableTf windowLevelTf(double level, double width, double maxAlpha = 0.6);

}  // namespace tilecast::viewer
