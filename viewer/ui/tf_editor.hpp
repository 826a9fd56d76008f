// The transfer-function editor: opacity control points over the volume's histogram, and colour
// control points on a gradient strip below it.
#pragma once

#include "model/tf_model.hpp"
#include "model/volume_info.hpp"

namespace tilecast::viewer {

/// Which point the editor holds between frames.
struct TfEditorState {
  int dragOpacity = -1, dragColour = -1;
  int selectedColour = 0;
};

/// Draws the editor at the cursor; returns true on a frame where the function changed.
bool tfEditor(EditableTf& tf, const VolumeInfo& volume, TfEditorState& state);

}  // namespace tilecast::viewer
