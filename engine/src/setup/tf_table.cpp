#include "setup/tf_table.hpp"

#include <algorithm>
#include <cmath>

namespace tilecast::detail {

TfTable::TfTable(const TransferFunction& tf, ValueRange dataRange, double stepMm) : m_stepMm(stepMm) {
  ValueRange d = tf.domain();
  double lo = std::max(dataRange.lo, d.lo), hi = std::min(dataRange.hi, d.hi);
  if (!(hi > lo)) {  // the data sees a constant part of the function
    lo = std::clamp(dataRange.lo, d.lo, d.hi);
    hi = lo + 1;
  }
  m_lo = float(lo);
  m_scale = float(double(kEntries - 1) / (hi - lo));
  m_entries.assign(kEntries + 2, TfEntry{0.f, 0.f, 0.f, 0.f});
  for (int i = 0; i < kEntries; ++i) {
    double v = lo + (hi - lo) * double(i) / double(kEntries - 1);
    Vec3 c = tf.colour(v);
    double sigma = tf.sigmaPerMm(v);
    double a = std::isinf(sigma) ? 1.0 : -std::expm1(-sigma * stepMm);
    m_entries[std::size_t(i) + 1] = {float(c.x), float(c.y), float(c.z), float(a)};
  }
  m_entries[kEntries + 1] = m_entries[kEntries];
}

PreIntegratedTable::PreIntegratedTable(const TfTable& table)
    : m_lo(table.lo()), m_scale(table.scale()) {
  // σ from the table's per-step opacity, so an entry is transparent here exactly when it is
  // there; an opacity of 1 becomes an extinction that leaves 1e-30 after one step.
  const double step = table.stepMm();
  m_nodes.resize(TfTable::kEntries);
  for (int i = 0; i < TfTable::kEntries; ++i) {
    const TfEntry& e = table.entry(i);
    Node& n = m_nodes[std::size_t(i)];
    n.sigma = e.alpha <= 0.f ? 0.0 : e.alpha >= 1.f ? 69.0 / step : -std::log1p(-double(e.alpha)) / step;
    n.sc[0] = n.sigma * e.r, n.sc[1] = n.sigma * e.g, n.sc[2] = n.sigma * e.b;
    if (i == 0) {
      n.s = 0, n.k[0] = n.k[1] = n.k[2] = 0;
    } else {
      const Node& p = m_nodes[std::size_t(i) - 1];
      n.s = p.s + 0.5 * (p.sigma + n.sigma);
      for (int c = 0; c < 3; ++c) n.k[c] = p.k[c] + 0.5 * (p.sc[c] + n.sc[c]);
    }
  }
}

}  // namespace tilecast::detail
