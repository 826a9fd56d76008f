// Cumulative DVH curves drawn into a PNG with OpenImageIO: axes, grid, one curve per structure,
// a legend. Text needs a TrueType font; without one the plot is drawn without labels.
#include "dvh_plot.hpp"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace tilecast::cli {

namespace {

constexpr int kWidth = 900, kHeight = 560;
constexpr int kLeft = 70, kRight = 230, kTop = 30, kBottom = 60;
constexpr int kCurvePoints = 600;

// Matplotlib's "tab10", so the plot reads like the project's other plots.
constexpr std::array<std::array<float, 3>, 10> kPalette{{{0.12f, 0.47f, 0.71f},
                                                         {1.00f, 0.50f, 0.05f},
                                                         {0.17f, 0.63f, 0.17f},
                                                         {0.84f, 0.15f, 0.16f},
                                                         {0.58f, 0.40f, 0.74f},
                                                         {0.55f, 0.34f, 0.29f},
                                                         {0.89f, 0.47f, 0.76f},
                                                         {0.50f, 0.50f, 0.50f},
                                                         {0.74f, 0.74f, 0.13f},
                                                         {0.09f, 0.75f, 0.81f}}};

const char* fontPath() {
  static const char* kCandidates[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                                      "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf"};
  for (const char* f : kCandidates)
    if (std::filesystem::exists(f)) return f;
  return "";
}

// A "nice" axis step (1, 2 or 5 × 10^n) giving about `ticks` intervals over span.
double niceStep(double span, int ticks) {
  double raw = span / ticks, mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}

class Canvas {
 public:
  explicit Canvas(double maxDoseGy)
      : m_buf(OIIO::ImageSpec(kWidth, kHeight, 3, OIIO::TypeDesc::UINT8)), m_xMax(maxDoseGy) {
    const float white[3] = {1, 1, 1};
    OIIO::ImageBufAlgo::fill(m_buf, white);
  }
  int x(double doseGy) const { return kLeft + int(std::lround((kWidth - kLeft - kRight) * doseGy / m_xMax)); }
  int y(double percent) const {
    return kHeight - kBottom - int(std::lround((kHeight - kTop - kBottom) * percent / 100));
  }
  void line(int x0, int y0, int x1, int y1, const std::array<float, 3>& c) {
    OIIO::ImageBufAlgo::render_line(m_buf, x0, y0, x1, y1, c);
  }
  void text(int px, int py, const std::string& s,
            OIIO::ImageBufAlgo::TextAlignX ax = OIIO::ImageBufAlgo::TextAlignX::Left) {
    const float black[3] = {0, 0, 0};
    if (m_fontOk && !OIIO::ImageBufAlgo::render_text(m_buf, px, py, s, 14, fontPath(), black, ax))
      m_fontOk = false;
  }
  bool fontOk() const { return m_fontOk; }
  bool write(const std::filesystem::path& file) { return m_buf.write(file.string()); }
  std::string error() const { return m_buf.geterror(); }
  double xMax() const { return m_xMax; }

 private:
  OIIO::ImageBuf m_buf;
  double m_xMax;
  bool m_fontOk = true;
};

void drawAxes(Canvas& c) {
  const std::array<float, 3> grid{0.85f, 0.85f, 0.85f}, axis{0, 0, 0};
  double step = niceStep(c.xMax(), 8);
  for (double d = 0; d <= c.xMax() + 1e-9; d += step) {
    c.line(c.x(d), c.y(0), c.x(d), c.y(100), grid);
    char label[32];
    std::snprintf(label, sizeof label, "%g", d);
    c.text(c.x(d), c.y(0) + 20, label, OIIO::ImageBufAlgo::TextAlignX::Center);
  }
  for (int p = 0; p <= 100; p += 20) {
    c.line(c.x(0), c.y(p), c.x(c.xMax()), c.y(p), grid);
    c.text(c.x(0) - 8, c.y(p) + 5, std::to_string(p), OIIO::ImageBufAlgo::TextAlignX::Right);
  }
  c.line(c.x(0), c.y(0), c.x(c.xMax()), c.y(0), axis);
  c.line(c.x(0), c.y(0), c.x(0), c.y(100), axis);
  c.text((c.x(0) + c.x(c.xMax())) / 2, kHeight - 15, "dose (Gy)", OIIO::ImageBufAlgo::TextAlignX::Center);
  c.text(8, kTop - 10, "volume (%)");
}

}  // namespace

void writeDvhPlot(const std::vector<StructureDvh>& dvhs, const std::filesystem::path& file) {
  double maxDose = 0;
  for (const StructureDvh& d : dvhs)
    if (d.voxels > 0) maxDose = std::max(maxDose, d.maxGy);
  maxDose = maxDose > 0 ? std::ceil(maxDose / niceStep(maxDose, 8)) * niceStep(maxDose, 8) : 1.0;
  Canvas canvas(maxDose);
  drawAxes(canvas);
  std::vector<double> doses(kCurvePoints + 1);
  for (int i = 0; i <= kCurvePoints; ++i) doses[std::size_t(i)] = maxDose * i / kCurvePoints;
  for (std::size_t s = 0; s < dvhs.size(); ++s) {
    const auto& colour = kPalette[s % kPalette.size()];
    std::vector<double> volume = cumulativeDvh(dvhs[s], doses);
    for (int i = 1; i <= kCurvePoints; ++i) {
      // Two pixels wide, so thin curves stay visible over the grid.
      for (int dy = 0; dy < 2; ++dy)
        canvas.line(canvas.x(doses[std::size_t(i - 1)]), canvas.y(volume[std::size_t(i - 1)]) + dy,
                    canvas.x(doses[std::size_t(i)]), canvas.y(volume[std::size_t(i)]) + dy, colour);
    }
    int ly = kTop + 10 + int(s) * 20, lx = kWidth - kRight + 20;
    for (int dy = -1; dy <= 1; ++dy) canvas.line(lx, ly + dy, lx + 24, ly + dy, colour);
    canvas.text(lx + 32, ly + 5, dvhs[s].name);
  }
  if (!canvas.fontOk())
    std::fprintf(stderr, "tilecast dvh: no TrueType font found (install fonts-dejavu-core); the plot has no labels\n");
  if (!canvas.write(file)) throw std::runtime_error(file.string() + ": cannot write the plot: " + canvas.error());
}

}  // namespace tilecast::cli
