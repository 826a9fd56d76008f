// The interactive viewer's entry point: a GLFW window (OpenGL 3.3 core, Dear ImGui) following a
// render server. `tilecast view` and `tilecast demo` call it; nothing else of viewer/ui is seen
// outside it.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include "tilecast/transport/curve.hpp"
#include "tilecast/transport/subscriber.hpp"

namespace tilecast::viewer {

struct WindowOptions {
  std::string endpoint;          ///< the server's control endpoint
  std::string script;            ///< --script FILE: run these commands, then stay open (unless quit)
  std::string session;           ///< a session to load once connected
  bool follow = false;           ///< show the frames that arrive; never send the camera
  int windowWidth = 1280, windowHeight = 800;
  std::string fill = "replicate";  ///< or "bilinear"
  int receiveHighWaterMark = 1000;
  transport::Delivery delivery = transport::Delivery::Auto;  ///< how tiles come (--delivery)
  bool statistics = true;        ///< the overlay, at start
  int quitAfterFrames = 0;       ///< > 0: close after this many complete frames were shown
  bool turntable = false;        ///< turn the camera a step after every complete frame
  double turntableStepDeg = 30;
  double scriptTimeoutS = 120;   ///< a script's wait-complete gives up after this long
  /// The camera to set once connected (NaN: leave the server's); as `render --azimuth ...`.
  double azimuthDeg = NAN, elevationDeg = NAN, zoom = NAN;
  /// CURVE: this viewer's key pair and the server's public key (--key, --server-key). Without it, plain TCP.
  std::optional<transport::CurveClientOptions> curve;
};

/// True if a window can be opened here (an X or Wayland display is set and answers). Leaves GLFW
/// initialised, connected to the display, for runViewerWindow().
bool displayAvailable();

/// Runs the window until it is closed, the script quits or the frame count is reached. Returns
/// the process exit code (0, or 1 after a script error, with the message on stderr). Throws
/// std::runtime_error if no window can be made (no display, no OpenGL 3.3).
int runViewerWindow(const WindowOptions& options);

}  // namespace tilecast::viewer
