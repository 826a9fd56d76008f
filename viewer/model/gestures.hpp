// Mouse gestures on the picture, as a small state machine over pointer events: left drag orbits,
// middle drag (or shift with the left button) pans, the wheel zooms. The window's GLFW callbacks
// and a script's synthetic drags feed the same calls.
#pragma once

#include "orbit_view.hpp"

namespace tilecast::viewer {

enum class PointerButton { Left, Middle, Right };

class Gestures {
 public:
  void press(PointerButton button, double xPx, double yPx, bool shift);
  void release(PointerButton button);
  /// Moves the pointer; returns true if that changed `view` (orbit or pan, mmPerPixel for pans).
  bool move(double xPx, double yPx, OrbitView& view, double mmPerPixel);
  /// Returns true if that changed `view`.
  bool wheel(double steps, OrbitView& view);
  bool dragging() const { return m_mode != Mode::None; }

 private:
  enum class Mode { None, Orbit, Pan };
  Mode m_mode = Mode::None;
  PointerButton m_button = PointerButton::Left;
  double m_x = 0, m_y = 0;
};

}  // namespace tilecast::viewer
