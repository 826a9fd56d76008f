#include "annotate.hpp"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "model/annotations.hpp"

namespace tilecast::cli {

namespace {

const char* fontPath() {
  static const char* kCandidates[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
                                      "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"};
  for (const char* f : kCandidates)
    if (std::filesystem::exists(f)) return f;
  return "";
}

class Painter {
 public:
  explicit Painter(Image& img) : m_img(img), m_buf(OIIO::ImageSpec(img.width, img.height, 4, OIIO::TypeDesc::FLOAT)) {
    m_buf.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, img.rgba.data());
  }
  ~Painter() { m_buf.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, m_img.rgba.data()); }

  void line(double x0, double y0, double x1, double y1, std::array<float, 3> c, int thickness) {
    const float rgba[4] = {c[0], c[1], c[2], 1};
    for (int d = -(thickness / 2); d <= thickness / 2; ++d)
      OIIO::ImageBufAlgo::render_line(m_buf, int(std::lround(x0)) + d, int(std::lround(y0)), int(std::lround(x1)) + d,
                                      int(std::lround(y1)), rgba);
  }
  void box(int x0, int y0, int x1, int y1, std::array<float, 3> c, bool filled) {
    const float rgba[4] = {c[0], c[1], c[2], 1};
    OIIO::ImageBufAlgo::render_box(m_buf, x0, y0, x1, y1, rgba, filled);
  }
  void text(double x, double y, const std::string& s, std::array<float, 3> c, int size) {
    const float rgba[4] = {c[0], c[1], c[2], 1};
    if (m_fontOk && !OIIO::ImageBufAlgo::render_text(m_buf, int(std::lround(x)), int(std::lround(y)), s, size,
                                                     fontPath(), rgba, OIIO::ImageBufAlgo::TextAlignX::Center,
                                                     OIIO::ImageBufAlgo::TextAlignY::Center))
      m_fontOk = false;
  }
  bool fontOk() const { return m_fontOk; }

 private:
  Image& m_img;
  OIIO::ImageBuf m_buf;
  bool m_fontOk = true;
};

void drawMarker(Painter& p, const viewer::OrientationMarker& m, const viewer::AnnotationLayout& l) {
  const int fontPx = std::max(10, int(l.markerRadius * 0.4));
  for (const viewer::MarkerAxis& a : m.axes) {
    const double px = l.markerX + a.dx * l.markerRadius, py = l.markerY + a.dy * l.markerRadius;
    const double nx = l.markerX - a.dx * l.markerRadius, ny = l.markerY - a.dy * l.markerRadius;
    const std::array<float, 3> dim{a.rgb[0] * 0.55f, a.rgb[1] * 0.55f, a.rgb[2] * 0.55f};
    p.line(nx, ny, l.markerX, l.markerY, dim, 1);
    p.line(l.markerX, l.markerY, px, py, a.rgb, 3);
    const double out = fontPx * 0.8;
    p.text(px + a.dx * out, py + a.dy * out, std::string(1, a.positive), a.rgb, fontPx);
    p.text(nx - a.dx * out, ny - a.dy * out, std::string(1, a.negative), dim, fontPx);
  }
}

void drawDoseBar(Painter& p, const viewer::DoseBar& bar, const viewer::AnnotationLayout& l) {
  const int steps = 32;
  for (int i = 0; i < steps; ++i) {
    std::array<float, 3> c = viewer::doseColour(double(i) / steps);
    if (!bar.active)
      for (float& v : c) v *= 0.3f;
    const int y0 = l.barY + l.barHeight - (i + 1) * l.barHeight / steps, y1 = l.barY + l.barHeight - i * l.barHeight / steps;
    p.box(l.barX, y0, l.barX + l.barWidth, y1, c, true);
  }
  p.box(l.barX, l.barY, l.barX + l.barWidth, l.barY + l.barHeight, {0.7f, 0.7f, 0.7f}, false);
  const int fontPx = std::max(9, l.barWidth);
  const std::array<float, 3> grey{0.8f, 0.8f, 0.8f};
  p.text(l.barX + l.barWidth / 2.0, l.barY - fontPx, bar.title, grey, fontPx);
  double lastLabelY = 1e9;
  for (const viewer::DoseBarTick& t : bar.ticks) {
    const double y = l.barY + l.barHeight * (1 - t.fraction);
    p.line(l.barX + l.barWidth, y, l.barX + l.barWidth + 4, y, grey, 1);
    if (std::abs(y - lastLabelY) < fontPx) continue;  // levels closer than a line of text: the first one's label
    lastLabelY = y;
    p.text(l.barX + l.barWidth + 8 + 3.0 * fontPx, y, t.label, bar.active ? grey : std::array<float, 3>{0.45f, 0.45f, 0.45f},
           int(fontPx * 0.8));
  }
}

}  // namespace

void annotateImage(Image& image, const Camera& camera, const Grid& grid, const viewer::DoseDisplay& dose) {
  const viewer::AnnotationLayout layout = viewer::annotationLayout(image.width, image.height);
  bool fontOk;
  {
    Painter p(image);
    drawMarker(p, viewer::orientationMarker(camera, grid), layout);
    drawDoseBar(p, viewer::doseBar(dose, false), layout);
    fontOk = p.fontOk();
  }
  if (!fontOk)
    std::fprintf(stderr, "tilecast render: no TrueType font found (install fonts-dejavu-core); annotations have no labels\n");
}

}  // namespace tilecast::cli
