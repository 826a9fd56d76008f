// Dose-volume histograms: gathering each structure's voxel doses, then order statistics.
#include "tilecast/dvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>

#include "volume/voxel_dispatch.hpp"

namespace tilecast {

namespace {

constexpr double kSameGridTolerance = 1e-6;
constexpr std::size_t kMaxBits = 16;
constexpr double kTenthCcMm3 = 100.0;

bool nearlyEqual(double a, double b) { return std::abs(a - b) <= kSameGridTolerance * std::max(1.0, std::abs(b)); }

bool sameGrid(const Grid& a, const Grid& b) {
  if (a.dims != b.dims) return false;
  for (int i = 0; i < 3; ++i) {
    if (!nearlyEqual(a.spacingMm[i], b.spacingMm[i]) || !nearlyEqual(a.originMm[i], b.originMm[i])) return false;
    for (int j = 0; j < 3; ++j)
      if (!nearlyEqual(a.direction.m[i][j], b.direction.m[i][j])) return false;
  }
  return true;
}

// Dose at a world point: trilinear within the dose grid's cells (clamped to the outer centres),
// nullopt outside them.
class DoseSampler {
 public:
  explicit DoseSampler(const Volume& dose)
      : m_dose(dose), m_voxelFromWorld(dose.grid().worldFromVoxelLinear().inverse()) {}

  bool inside(Vec3 ijk) const {
    const auto& d = m_dose.grid().dims;
    for (int a = 0; a < 3; ++a)
      if (ijk[a] < -0.5 || ijk[a] > double(d[a]) - 0.5) return false;
    return true;
  }
  Vec3 voxelOf(Vec3 worldMm) const { return m_voxelFromWorld * (worldMm - m_dose.grid().originMm); }

  double at(Vec3 ijk) const {
    const auto& d = m_dose.grid().dims;
    std::int64_t i0[3], i1[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
      double x = std::clamp(ijk[a], 0.0, double(d[a] - 1));
      i0[a] = std::int64_t(std::floor(x));
      i1[a] = std::min(i0[a] + 1, d[a] - 1);
      f[a] = x - double(i0[a]);
    }
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
      double w = (c & 1 ? f[0] : 1 - f[0]) * (c & 2 ? f[1] : 1 - f[1]) * (c & 4 ? f[2] : 1 - f[2]);
      if (w == 0) continue;
      sum += w * m_dose.value(c & 1 ? i1[0] : i0[0], c & 2 ? i1[1] : i0[1], c & 4 ? i1[2] : i0[2]);
    }
    return sum;
  }

 private:
  const Volume& m_dose;
  Mat3 m_voxelFromWorld;
};

struct Gathered {
  std::vector<std::vector<double>> doses;  // per structure slot
  std::vector<std::int64_t> outside;
};

// Structure slots a voxel belongs to: bits of a mask, or one label.
template <class T>
void slotsOf(T value, StructureEncoding encoding, std::vector<std::size_t>& slots) {
  slots.clear();
  if constexpr (std::is_floating_point_v<T>) {
    if (!(value == std::floor(value)) || value < 0 || value > 65535)
      throw std::invalid_argument("structure voxel value " + std::to_string(value) + " is not a label or bit mask");
  }
  auto v = std::int64_t(value);
  if (v < 0) throw std::invalid_argument("negative structure value " + std::to_string(v));
  if (v == 0) return;
  if (encoding == StructureEncoding::Labels) {
    slots.push_back(std::size_t(v - 1));
    return;
  }
  for (std::size_t b = 0; b < kMaxBits; ++b)
    if (v >> b & 1) slots.push_back(b);
}

template <class T>
Gathered gather(const Volume& dose, const Volume& structures, StructureEncoding encoding) {
  Gathered g;
  const Grid& sg = structures.grid();
  bool same = sameGrid(dose.grid(), sg);
  DoseSampler sampler(dose);
  std::span<const T> labels = structures.voxels<T>();
  std::vector<std::size_t> slots;
  for (std::int64_t k = 0; k < sg.dims[2]; ++k)
    for (std::int64_t j = 0; j < sg.dims[1]; ++j)
      for (std::int64_t i = 0; i < sg.dims[0]; ++i) {
        slotsOf(labels[std::size_t(structures.index(i, j, k))], encoding, slots);
        if (slots.empty()) continue;
        bool outside = false;
        double d = 0;
        if (same) {
          d = dose.value(i, j, k);
        } else {
          Vec3 ijk = sampler.voxelOf(sg.worldFromVoxel({double(i), double(j), double(k)}));
          outside = !sampler.inside(ijk);
          d = outside ? 0.0 : sampler.at(ijk);
        }
        for (std::size_t s : slots) {
          if (s >= g.doses.size()) g.doses.resize(s + 1), g.outside.resize(s + 1);
          if (outside) ++g.outside[s];
          if (!std::isnan(d)) g.doses[s].push_back(d);
        }
      }
  return g;
}

std::string defaultName(StructureEncoding encoding, std::size_t slot) {
  return encoding == StructureEncoding::Labels ? "label " + std::to_string(slot + 1) : "bit " + std::to_string(slot);
}

}  // namespace

double percentile(std::span<const double> sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  double rank = std::clamp(p, 0.0, 100.0) / 100.0 * double(sorted.size() - 1);
  auto lo = std::size_t(std::floor(rank));
  std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  double frac = rank - double(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

StructureDvh dvhFromDoses(std::string name, std::vector<double> dosesGy, double voxelVolumeMm3,
                          std::span<const double> vGy) {
  StructureDvh out;
  out.name = std::move(name);
  std::sort(dosesGy.begin(), dosesGy.end());
  const std::vector<double>& d = dosesGy;
  auto n = double(d.size());
  out.voxels = std::int64_t(d.size());
  out.volumeCc = n * voxelVolumeMm3 / 1000.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.minGy = d.empty() ? nan : d.front();
  out.maxGy = d.empty() ? nan : d.back();
  out.meanGy = d.empty() ? nan : std::accumulate(d.begin(), d.end(), 0.0) / n;
  auto dx = [&](double x) { return percentile(d, 100.0 - x); };
  out.d99Gy = dx(99), out.d98Gy = dx(98), out.d95Gy = dx(95), out.d50Gy = dx(50), out.d2Gy = dx(2), out.d1Gy = dx(1);
  // numpy rounds halves to even (np.round(12.5) == 12); so does nearbyint in the default mode.
  double tenthCcVoxels = std::max(1.0, std::nearbyint(kTenthCcMm3 / voxelVolumeMm3));
  out.d01ccGy = percentile(d, 100.0 - 100.0 * tenthCcVoxels / n);
  for (double x : vGy) {
    auto atLeast = double(d.end() - std::lower_bound(d.begin(), d.end(), x));
    out.v.push_back({x, d.empty() ? nan : 100.0 * atLeast / n, atLeast * voxelVolumeMm3 / 1000.0});
  }
  out.sortedDosesGy = std::move(dosesGy);
  return out;
}

std::vector<double> cumulativeDvh(const StructureDvh& dvh, std::span<const double> dosesGy) {
  const std::vector<double>& d = dvh.sortedDosesGy;
  std::vector<double> out;
  for (double x : dosesGy) {
    auto atLeast = double(d.end() - std::lower_bound(d.begin(), d.end(), x));
    out.push_back(d.empty() ? 0.0 : 100.0 * atLeast / double(d.size()));
  }
  return out;
}

std::vector<StructureDvh> computeDvh(const Volume& dose, const Volume& structures, const StructureMasks& masks,
                                     const DvhOptions& options) {
  if (dose.empty() || structures.empty()) throw std::invalid_argument("computeDvh: an empty volume");
  if (masks.encoding == StructureEncoding::Bitmask && structures.type() == VoxelType::F32)
    throw std::invalid_argument("a bit mask must hold integers (u8 or u16), not f32");
  Gathered g = detail::withVoxelType(structures.type(), [&](auto tag) {
    return gather<decltype(tag)>(dose, structures, masks.encoding);
  });
  std::size_t slots = std::max(g.doses.size(), masks.names.size());
  g.doses.resize(slots);
  g.outside.resize(slots);
  const Vec3 s = structures.grid().spacingMm;
  double voxelMm3 = s.x * s.y * s.z;
  std::vector<StructureDvh> out;
  for (std::size_t slot = 0; slot < slots; ++slot) {
    bool named = slot < masks.names.size() && !masks.names[slot].empty();
    if (!named && g.doses[slot].empty() && g.outside[slot] == 0) continue;
    std::string name = named ? masks.names[slot] : defaultName(masks.encoding, slot);
    out.push_back(dvhFromDoses(std::move(name), std::move(g.doses[slot]), voxelMm3, options.vGy));
    out.back().voxelsOutsideDose = g.outside[slot];
  }
  return out;
}

std::vector<Field> structureFields(const Volume& structures, const StructureMasks& masks) {
  if (structures.empty()) throw std::invalid_argument("structures: an empty volume");
  if (masks.encoding == StructureEncoding::Bitmask && structures.type() == VoxelType::F32)
    throw std::invalid_argument("a bit mask must hold integers (u8 or u16), not f32");
  // Each structure's voxel bounding box, in one pass.
  struct Box {
    std::int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {-1, -1, -1};
  };
  std::vector<Box> boxes;
  const auto& d = structures.grid().dims;
  auto forEachSlot = [&](double value, auto fn) {
    if (!(value > 0)) return;
    if (masks.encoding == StructureEncoding::Labels) {
      if (value != std::floor(value) || value > 65535)
        throw std::invalid_argument("structures: a label must be a whole number up to 65535, got " +
                                    std::to_string(value));
      fn(std::size_t(value) - 1);
      return;
    }
    const auto bits = std::uint64_t(value);
    for (std::size_t b = 0; b < kMaxBits; ++b)
      if (bits >> b & 1) fn(b);
  };
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i)
        forEachSlot(structures.value(i, j, k), [&](std::size_t slot) {
          if (slot >= boxes.size()) boxes.resize(slot + 1);
          const std::int64_t at[3] = {i, j, k};
          for (int a = 0; a < 3; ++a)
            boxes[slot].lo[a] = std::min(boxes[slot].lo[a], at[a]), boxes[slot].hi[a] = std::max(boxes[slot].hi[a], at[a]);
        });
  // Distinct colours for up to ten structures, then again.
  static constexpr Vec3 kPalette[] = {{0.90, 0.30, 0.25}, {0.25, 0.60, 0.95}, {0.95, 0.75, 0.20}, {0.55, 0.85, 0.35},
                                      {0.80, 0.45, 0.90}, {0.30, 0.85, 0.80}, {0.95, 0.55, 0.70}, {0.75, 0.75, 0.75},
                                      {0.60, 0.40, 0.20}, {0.20, 0.45, 0.25}};
  std::vector<Field> out;
  for (std::size_t slot = 0; slot < boxes.size(); ++slot) {
    const Box& b = boxes[slot];
    if (b.hi[0] < 0) continue;  // no voxel
    // Two voxels of margin: the smoothing below spreads the mask by one.
    constexpr std::int64_t m = 2;
    Grid g = structures.grid();
    for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = b.hi[a] - b.lo[a] + 1 + 2 * m;
    g.originMm = structures.grid().worldFromVoxel({double(b.lo[0] - m), double(b.lo[1] - m), double(b.lo[2] - m)});
    Volume mask(g, VoxelType::F32);
    std::span<float> v = mask.voxels<float>();
    const std::int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
    for (std::int64_t k = b.lo[2]; k <= b.hi[2]; ++k)
      for (std::int64_t j = b.lo[1]; j <= b.hi[1]; ++j)
        for (std::int64_t i = b.lo[0]; i <= b.hi[0]; ++i)
          forEachSlot(structures.value(i, j, k), [&](std::size_t s) {
            if (s == slot) v[std::size_t((i - b.lo[0] + m) + nx * ((j - b.lo[1] + m) + ny * (k - b.lo[2] + m)))] = 1;
          });
    // A binomial [1 2 1]/4 filter along each axis: the 0.5 surface of a voxel mask without its
    // staircase, as far from the mask's boundary faces as a voxel's rounding.
    const std::int64_t strides[3] = {1, nx, nx * ny}, dims[3] = {nx, ny, nz};
    std::vector<float> line;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t s = strides[a], n = dims[a];
      line.resize(std::size_t(n));
      for (std::int64_t start = 0; start < nx * ny * nz; ++start) {
        if ((start / s) % n != 0) continue;  // the first voxel of each line along axis a
        for (std::int64_t x = 0; x < n; ++x) line[std::size_t(x)] = v[std::size_t(start + x * s)];
        for (std::int64_t x = 1; x + 1 < n; ++x)
          v[std::size_t(start + x * s)] =
              0.25f * line[std::size_t(x - 1)] + 0.5f * line[std::size_t(x)] + 0.25f * line[std::size_t(x + 1)];
      }
    }
    mask.metadata = structures.metadata;
    mask.updateRange();
    const bool named = slot < masks.names.size() && !masks.names[slot].empty();
    Field f{named ? masks.names[slot] : defaultName(masks.encoding, slot), FieldKind::Structure,
            std::make_shared<const Volume>(std::move(mask)), {}};
    f.colour = kPalette[out.size() % std::size(kPalette)];
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace tilecast
