// A transfer function tabulated for one sample step: colour and per-step opacity.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/check.hpp"
#include "core/float_math.hpp"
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

  // NaN is missing data: fully transparent, whatever the function says. Without a branch: NaN
  // fails both comparisons and reads the transparent entry kept just before the table.
  TILECAST_HOT TfEntry lookup(float v) const {
    const float u = position(v);
    const int i = int(u);
    const float f = u - float(i);
    const TfEntry& a = table()[i];
    const TfEntry& b = table()[i + 1];
    return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b),
            a.alpha + f * (b.alpha - a.alpha)};
  }
  // Where a lookup of v reads: entry int(u) and, with weight u − int(u), the next one; −1 for
  // NaN (the transparent entry kept before the table).
  TILECAST_HOT float position(float v) const {
    const float x = (v - m_lo) * m_scale;
    return x >= 0.f ? minOf(x, float(kEntries - 1)) : (x < 0.f ? 0.f : -1.f);
  }
  struct EntrySpan {
    int first, last;  // inclusive
  };
  // The entries that lookups of the values in [lo, hi] read with a non-zero weight, exactly (no
  // margin): position() is monotone in the value, and a value at a whole position k reads entry k
  // alone (a + 0·(b − a) is a). A range below the table reads entry 0 alone. Precondition:
  // lo ≤ hi, both finite.
  EntrySpan entriesRead(float lo, float hi) const {
    const float a = position(lo), b = position(hi);
    const int whole = int(b);
    return {int(a), b > float(whole) ? whole + 1 : whole};
  }
  // The same for pre-integration, whose positions are computed in double: one entry of margin each
  // side for the rounding between double and float, except for a range wholly below or above the
  // table, where the function is constant in both.
  EntrySpan entriesReadIntegrated(float lo, float hi) const {
    const double a = (double(lo) - double(m_lo)) * double(m_scale), b = (double(hi) - double(m_lo)) * double(m_scale);
    if (b <= 0) return {0, 0};
    if (a >= double(kEntries - 1)) return {kEntries - 1, kEntries};
    return {std::max(indexOf(lo) - 1, 0), std::min(indexOf(hi) + 2, kEntries)};
  }
  double stepMm() const { return m_stepMm; }
  float lo() const { return m_lo; }
  float scale() const { return m_scale; }
  const TfEntry& entry(int i) const { return table()[i]; }
  // The entries as lookup() reads them, from the transparent one kept for NaN (entry −1) to the
  // copy of the last (entry kEntries).
  const TfEntry* rawEntries() const { return m_entries.data(); }
  // The entry a lookup of v starts from (clamped like lookup()).
  int indexOf(float v) const {
    const float u = clampLow((v - m_lo) * m_scale, 0.f, float(kEntries - 1));
    return int(u);
  }
  // Whether every entry has non-zero opacity: no value but NaN is transparent.
  bool everyEntryVisible() const {
    for (int i = 0; i <= kEntries; ++i)
      if (!(table()[i].alpha > 0.f)) return false;
    return true;
  }
  // prefix[i] = number of entries before i with non-zero opacity (kEntries + 2 values), so that
  // a run of entries is fully transparent when the difference of two prefixes is 0.
  std::vector<std::uint32_t> opaquePrefix() const {
    std::vector<std::uint32_t> p(kEntries + 2, 0);
    for (int i = 0; i <= kEntries; ++i) p[std::size_t(i) + 1] = p[std::size_t(i)] + (table()[i].alpha > 0.f);
    return p;
  }

 private:
  const TfEntry* table() const { return m_entries.data() + 1; }
  // kEntries + 2: a transparent entry for NaN, the table, a copy of its last entry for the
  // interpolation.
  std::vector<TfEntry> m_entries;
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

// Pre-integrated classification (Engel, Kraus & Ertl 2001) of a segment whose value runs linearly
// from vFront to vBack, built from a TfTable so that it is transparent exactly where the table is.
// Extinction σ and colour are taken as linear between the table's entries; with integrals of σ and
// σ·c over the value, any segment length works without a 2D table:
//   optical depth  D = len · (S(ub) − S(uf)) / (ub − uf),   S(u) = ∫₀ᵘ σ,
//   colour         c = (K(ub) − K(uf)) / (S(ub) − S(uf)),   K(u) = ∫₀ᵘ σ·c,
// i.e. the segment's opacity is exact and its colour is the extinction-weighted mean over the
// values it crosses (exact for a colour constant over them, and for a homogeneous segment).
// Outside the table the function is constant, so the integrals continue linearly.
class PreIntegratedTable {
 public:
  PreIntegratedTable() = default;
  explicit PreIntegratedTable(const TfTable& table);

  bool enabled() const { return !m_nodes.empty(); }

  // A value with its integrals, computed once per point and shared by the two segments that meet
  // there.
  struct Point {
    double u;        // position in table entries, unclamped
    double s, k[3];  // S(u), K(u)
  };
  TILECAST_HOT Point point(float v) const {
    if (v != v) return {NAN, 0, {0, 0, 0}};
    const double u = indexCoordinate(v);
    const Integrals i = integralsAt(u);
    return {u, i.s, {i.k[0], i.k[1], i.k[2]}};
  }
  // Opacity 0 means the colour is not computed (it would not be used). A segment with a NaN end
  // is transparent: NaN is missing data, as in TfTable::lookup.
  TILECAST_HOT TfEntry segment(const Point& f, const Point& b, float lenMm) const {
    const double du = b.u - f.u;
    if (du != du) return {0.f, 0.f, 0.f, 0.f};
    double sigma, cr, cg, cb;
    if (std::fabs(du) < 1e-4) {  // a constant value: the integrals' quotients become point values
      const Integrand m = integrandAt(0.5 * (f.u + b.u));
      if (!(m.sigma > 0)) return {0.f, 0.f, 0.f, 0.f};
      sigma = m.sigma;
      cr = m.sc[0] / sigma, cg = m.sc[1] / sigma, cb = m.sc[2] / sigma;
    } else {
      const double dS = b.s - f.s;
      if (dS == 0) return {0.f, 0.f, 0.f, 0.f};
      sigma = dS / du;
      cr = (b.k[0] - f.k[0]) / dS, cg = (b.k[1] - f.k[1]) / dS, cb = (b.k[2] - f.k[2]) / dS;
    }
    // Float is enough here: the opacity is used in float, the transmission kept in double.
    const float alpha = -std::expm1(-float(sigma) * lenMm);
    return {float(cr), float(cg), float(cb), alpha};
  }

 private:
  struct Node {
    double s, k[3];       // integrals from entry 0 to this entry
    double sigma, sc[3];  // σ and σ·c at this entry
  };
  struct Integrand { double sigma, sc[3]; };
  struct Integrals { double s, k[3]; };

  // The value's position in table entries (v not NaN), clamped far beyond the table.
  double indexCoordinate(float v) const {
    return std::clamp((double(v) - m_lo) * m_scale, -kFar, kLast + kFar);
  }
  // Entry i and the fraction within [i, i+1], with the function constant outside the table.
  void locate(double u, int& i, double& f) const {
    const double c = std::clamp(u, 0.0, kLast);
    i = std::min(int(c), int(kLast) - 1);
    f = c - double(i);
  }
  Integrand integrandAt(double u) const {
    int i;
    double f;
    locate(u, i, f);
    const Node &a = m_nodes[std::size_t(i)], &b = m_nodes[std::size_t(i) + 1];
    return {a.sigma + f * (b.sigma - a.sigma),
            {a.sc[0] + f * (b.sc[0] - a.sc[0]), a.sc[1] + f * (b.sc[1] - a.sc[1]), a.sc[2] + f * (b.sc[2] - a.sc[2])}};
  }
  Integrals integralsAt(double u) const {
    if (u <= 0) {  // constant below the table
      const Node& a = m_nodes.front();
      return {u * a.sigma, {u * a.sc[0], u * a.sc[1], u * a.sc[2]}};
    }
    if (u >= kLast) {  // constant above it
      const Node& a = m_nodes[std::size_t(kLast)];
      const double x = u - kLast;
      return {a.s + x * a.sigma, {a.k[0] + x * a.sc[0], a.k[1] + x * a.sc[1], a.k[2] + x * a.sc[2]}};
    }
    int i;
    double f;
    locate(u, i, f);
    const Node &a = m_nodes[std::size_t(i)], &b = m_nodes[std::size_t(i) + 1];
    // ∫₀ᶠ of the linear interpolant between the entries: the trapezoid up to f.
    const double h = 0.5 * f * f;
    auto part = [&](double ya, double yb) { return ya * f + (yb - ya) * h; };
    return {a.s + part(a.sigma, b.sigma),
            {a.k[0] + part(a.sc[0], b.sc[0]), a.k[1] + part(a.sc[1], b.sc[1]), a.k[2] + part(a.sc[2], b.sc[2])}};
  }

  static constexpr double kLast = TfTable::kEntries - 1;
  static constexpr double kFar = 1e12;  // far enough that a longer run changes nothing
  std::vector<Node> m_nodes;  // one per table entry
  double m_lo = 0, m_scale = 0;
};

}  // namespace tilecast::detail
