// A transfer function tabulated for one sample step: colour and per-step opacity.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "tilecast/transfer_function.hpp"

namespace tilecast::detail {

struct TfEntry {
  float r, g, b;  // colour, not premultiplied
  float alpha;    // opacity of one step of stepMm
};

class TfTable {
 public:
  static constexpr int kEntries = 4096;

  TfTable() = default;
  // Tabulates over the part of `dataRange` where the function changes; outside that part the
  // function is constant, so clamping the lookup is exact.
  TfTable(const TransferFunction& tf, ValueRange dataRange, double stepMm);

  TfEntry lookup(float v) const {
    float u = (v - m_lo) * m_scale;
    u = std::fmin(std::fmax(u, 0.f), float(kEntries - 1));  // also maps NaN to 0
    int i = int(u);
    float f = u - float(i);
    const TfEntry& a = m_entries[i];
    const TfEntry& b = m_entries[i + 1];
    return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b),
            a.alpha + f * (b.alpha - a.alpha)};
  }
  double stepMm() const { return m_stepMm; }
  // The entry a lookup of v starts from (clamped like lookup()).
  int indexOf(float v) const {
    float u = std::fmin(std::fmax((v - m_lo) * m_scale, 0.f), float(kEntries - 1));
    return int(u);
  }
  // prefix[i] = number of entries before i with non-zero opacity (kEntries + 2 values), so that
  // a run of entries is fully transparent when the difference of two prefixes is 0.
  std::vector<std::uint32_t> opaquePrefix() const {
    std::vector<std::uint32_t> p(m_entries.size() + 1, 0);
    for (std::size_t i = 0; i < m_entries.size(); ++i) p[i + 1] = p[i] + (m_entries[i].alpha > 0.f);
    return p;
  }

 private:
  std::vector<TfEntry> m_entries;  // kEntries + 1, the last a copy for the interpolation
  float m_lo = 0, m_scale = 0;
  double m_stepMm = 1;
};

// Opacity of a segment of length lenMm given the opacity alphaStep of one full step:
// 1 − (1 − a)^(len/step), evaluated without cancellation.
inline float rescaleAlpha(float alphaStep, float lenOverStep) {
  if (alphaStep <= 0.f) return 0.f;
  if (alphaStep >= 1.f) return 1.f;
  return float(-std::expm1(std::log1p(-double(alphaStep)) * double(lenOverStep)));
}

}  // namespace tilecast::detail
