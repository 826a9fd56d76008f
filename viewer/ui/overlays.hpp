// What is drawn over the view: the statistics overlay, the orientation marker, the dose colour
// bar, the key help and the status banner (a lost server, a refused request).
#pragma once

namespace tilecast::viewer {

class ViewerApp;
struct Layout;

/// Draws the overlays and records the statistics overlay's rectangle in `layout`.
void drawOverlays(ViewerApp& app, Layout& layout);
void drawStatusBanner(ViewerApp& app, const Layout& layout);

}  // namespace tilecast::viewer
