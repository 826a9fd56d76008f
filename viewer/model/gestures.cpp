#include "gestures.hpp"

namespace tilecast::viewer {

void Gestures::press(PointerButton button, double x, double y, bool shift) {
  if (m_mode != Mode::None) return;  // a second button during a drag changes nothing
  if (button == PointerButton::Left) m_mode = shift ? Mode::Pan : Mode::Orbit;
  else if (button == PointerButton::Middle) m_mode = Mode::Pan;
  else return;
  m_button = button;
  m_x = x;
  m_y = y;
}

void Gestures::release(PointerButton button) {
  if (m_mode != Mode::None && button == m_button) m_mode = Mode::None;
}

bool Gestures::move(double x, double y, OrbitView& view, double mmPerPx) {
  const double dx = x - m_x, dy = y - m_y;
  m_x = x;
  m_y = y;
  if (m_mode == Mode::None || (dx == 0 && dy == 0)) return false;
  view = m_mode == Mode::Orbit ? orbitBy(view, dx, dy) : panBy(view, dx, dy, mmPerPx);
  return true;
}

bool Gestures::wheel(double steps, OrbitView& view) {
  if (steps == 0) return false;
  view = zoomBy(view, steps);
  return true;
}

}  // namespace tilecast::viewer
