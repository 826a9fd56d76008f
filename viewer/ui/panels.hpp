// The control panel down the window's left side: connection, camera, transfer function,
// rendering, dose, structures, crop and sessions.
#pragma once

namespace tilecast::viewer {

class ViewerApp;

void drawControlPanel(ViewerApp& app, int widthPx);

}  // namespace tilecast::viewer
