// Trilinear reconstruction and central-difference gradients over native voxel types, in the linear
// and the blocked layout. The hot loop of the ray caster: no allocation, no virtual calls, no
// branches on type or layout (a frame picks its sampler type once).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

#include "core/check.hpp"
#include "core/float_math.hpp"
#include "render/simd.hpp"
#include "tilecast/volume.hpp"
#include "volume/blocked_voxels.hpp"

namespace tilecast::detail {

// The eight corner values of a cell, interpolated in x, then y, then z. Both layouts' samplers call
// this, so they agree bit for bit.
TILECAST_HOT float trilinear(float c000, float c100, float c010, float c110, float c001, float c101, float c011,
                       float c111, float fx, float fy, float fz) {
  float c00 = c000 + fx * (c100 - c000), c10 = c010 + fx * (c110 - c010);
  float c01 = c001 + fx * (c101 - c001), c11 = c011 + fx * (c111 - c011);
  float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}

// Gradient in index space (value per voxel step), by central differences one voxel apart.
template <class S> TILECAST_HOT Vec3f centralGradient(const S& s, float x, float y, float z) {
  return {0.5f * (s.sample(x + 1, y, z) - s.sample(x - 1, y, z)),
          0.5f * (s.sample(x, y + 1, z) - s.sample(x, y - 1, z)),
          0.5f * (s.sample(x, y, z + 1) - s.sample(x, y, z - 1))};
}

// The same gradient away from the faces, from one cell: a central difference of trilinear samples
// is the trilinear interpolation of the voxels' differences, so each component is one
// interpolation (32 voxel reads and one cell lookup instead of 48 and six). v(a, b, c) reads the
// voxel at (i + a, j + b, k + c) of the cell (i, j, k), for a, b, c in −1 … 2.
template <class Fetch> TILECAST_HOT Vec3f cellGradient(const Fetch& v, float fx, float fy, float fz) {
  auto dx = [&](int a, int b, int c) __attribute__((always_inline)) { return 0.5f * (v(a + 1, b, c) - v(a - 1, b, c)); };
  auto dy = [&](int a, int b, int c) __attribute__((always_inline)) { return 0.5f * (v(a, b + 1, c) - v(a, b - 1, c)); };
  auto dz = [&](int a, int b, int c) __attribute__((always_inline)) { return 0.5f * (v(a, b, c + 1) - v(a, b, c - 1)); };
  return {trilinear(dx(0, 0, 0), dx(1, 0, 0), dx(0, 1, 0), dx(1, 1, 0), dx(0, 0, 1), dx(1, 0, 1), dx(0, 1, 1),
                    dx(1, 1, 1), fx, fy, fz),
          trilinear(dy(0, 0, 0), dy(1, 0, 0), dy(0, 1, 0), dy(1, 1, 0), dy(0, 0, 1), dy(1, 0, 1), dy(0, 1, 1),
                    dy(1, 1, 1), fx, fy, fz),
          trilinear(dz(0, 0, 0), dz(1, 0, 0), dz(0, 1, 0), dz(1, 1, 0), dz(0, 0, 1), dz(1, 0, 1), dz(0, 1, 1),
                    dz(1, 1, 1), fx, fy, fz)};
}

// Finds the cell of a sample and its fractions, clamping to the edge the same way for every
// layout: integer coordinates are voxel centres, an axis of one voxel has a single cell.
class CellLocator {
 public:
  struct Cell {
    std::int64_t i, j, k;
    float fx, fy, fz;
  };
  CellLocator() = default;
  explicit CellLocator(const std::array<std::int64_t, 3>& dims)
      : m_max{float(dims[0] - 1), float(dims[1] - 1), float(dims[2] - 1)},
        m_interiorEnd{float(dims[0] - 2), float(dims[1] - 2), float(dims[2] - 2)},
        m_last{std::max<std::int64_t>(dims[0] - 2, 0), std::max<std::int64_t>(dims[1] - 2, 0),
               std::max<std::int64_t>(dims[2] - 2, 0)} {}
  TILECAST_HOT Cell locate(float x, float y, float z) const {
    x = clampLow(x, 0.f, m_max[0]);
    y = clampLow(y, 0.f, m_max[1]);
    z = clampLow(z, 0.f, m_max[2]);
    std::int64_t i = std::min<std::int64_t>(std::int64_t(x), m_last[0]);
    std::int64_t j = std::min<std::int64_t>(std::int64_t(y), m_last[1]);
    std::int64_t k = std::min<std::int64_t>(std::int64_t(z), m_last[2]);
    TILECAST_DCHECK(i >= 0 && j >= 0 && k >= 0);  // NaN coordinates clamp to 0 above
    return {i, j, k, x - float(i), y - float(j), z - float(k)};
  }
  // Whether the cell and its neighbours on every side are inside the volume, so that the taps one
  // voxel away need no clamping (then cellGradient applies). False for NaN.
  TILECAST_HOT bool interior(float x, float y, float z) const {
    return x >= 1.f && y >= 1.f && z >= 1.f && x < m_interiorEnd[0] && y < m_interiorEnd[1] && z < m_interiorEnd[2];
  }

 private:
  float m_max[3] = {0, 0, 0};
  float m_interiorEnd[3] = {0, 0, 0};
  std::int64_t m_last[3] = {0, 0, 0};
};

// Sample k of a run: o + t·d at t = t0 + (float(k) + 0.5)·step, the arithmetic every kernel mirrors.
TILECAST_HOT Vec3f runPoint(Vec3f o, Vec3f d, float t0, float step, std::int64_t k) {
  const float t = t0 + (float(k) + 0.5f) * step;
  return {o.x + t * d.x, o.y + t * d.y, o.z + t * d.z};
}

// A run of samples one at a time: what every sampler's run() computes.
template <class S>
TILECAST_HOT void runScalar(const S& s, Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n, float* out) {
  for (int i = 0; i < n; ++i) {
    const Vec3f p = runPoint(o, d, t0, step, k0 + i);
    out[i] = s.sample(p.x, p.y, p.z);
  }
}

// The samples of such a run whose cells may be visible, one at a time, as a sampler's
// runVisible() lists them (SampleVisibleRunFn): idx[q] = i, out[q] = the sample, for q below the
// count returned.
template <class S>
TILECAST_HOT int runVisibleScalar(const S& s, const CellLocator& locator, const VoxelCells& cells, Vec3f o, Vec3f d,
                                  float t0, float step, std::int64_t k0, int n, std::int32_t* idx, float* out) {
  int q = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3f p = runPoint(o, d, t0, step, k0 + i);
    const CellLocator::Cell c = locator.locate(p.x, p.y, p.z);
    if (!cells.visible(c.i, c.j, c.k)) continue;
    idx[q] = i;
    out[q++] = s.sample(p.x, p.y, p.z);
  }
  return q;
}

// out[i] and (gx, gy, gz)[i]: the sample and the gradient at p, one point at a time.
template <class S>
TILECAST_HOT void valueAndGradientAt(const S& s, Vec3f p, int i, float* out, float* gx, float* gy, float* gz) {
  out[i] = s.sample(p.x, p.y, p.z);
  const Vec3f g = s.gradient(p.x, p.y, p.z);
  gx[i] = g.x, gy[i] = g.y, gz[i] = g.z;
}

// The samples of a run with their gradients, one at a time (the samplers' valuesAndGradients()).
template <class S>
TILECAST_HOT void valuesAndGradientsScalar(const S& s, Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n,
                                           float* out, float* gx, float* gy, float* gz) {
  for (int i = 0; i < n; ++i) valueAndGradientAt(s, runPoint(o, d, t0, step, k0 + i), i, out, gx, gy, gz);
}

// Gradients one at a time.
template <class S>
TILECAST_HOT void gradientsScalar(const S& s, const float* xs, const float* ys, const float* zs, int n, float* gx,
                                  float* gy, float* gz) {
  for (int i = 0; i < n; ++i) {
    const Vec3f g = s.gradient(xs[i], ys[i], zs[i]);
    gx[i] = g.x, gy[i] = g.y, gz[i] = g.z;
  }
}

// Samples in voxel index space: integer coordinates are voxel centres. Outside [0, n−1] the
// edge value is repeated (clamp to edge), so the half voxel at each face of the volume's cell
// box is well defined. An axis of size 1 is constant along that axis.
template <class T> class Sampler {
 public:
  Sampler() = default;
  explicit Sampler(const Volume& volume)
      : m_data(volume.voxels<T>().data()), m_cells(volume.grid().dims),
        m_nx(volume.grid().dims[0]), m_ny(volume.grid().dims[1]), m_nz(volume.grid().dims[2]) {
    m_sy = m_nx;
    m_sz = m_nx * m_ny;
    m_dx = m_nx > 1 ? 1 : 0;
    m_dy = m_ny > 1 ? m_sy : 0;
    m_dz = m_nz > 1 ? m_sz : 0;
    const RunKernels kernels = runKernels(volume);
    m_run = kernels.sample;
    m_gradientRun = kernels.gradient;
    m_shadeRun = kernels.shade;
    m_runVisible = kernels.sampleVisible;
    m_packet = kernels.packet;
    m_shadeLitRun = kernels.shadeLit;
    m_valueGradientRun = kernels.valueGradient;
    if (m_run) {
      m_view.data = volume.bytes().data();
      m_view.sy = std::int32_t(m_sy), m_view.sz = std::int32_t(m_sz);
      m_view.dy = std::int32_t(m_dy), m_view.dz = std::int32_t(m_dz);
      for (int a = 0; a < 3; ++a) {
        m_view.max[a] = float(volume.grid().dims[a] - 1);
        m_view.last[a] = std::int32_t(std::max<std::int64_t>(volume.grid().dims[a] - 2, 0));
      }
    }
  }

  TILECAST_HOT float sample(float x, float y, float z) const {
    const CellLocator::Cell c = m_cells.locate(x, y, z);
    const T* p = m_data + c.i + c.j * m_sy + c.k * m_sz;
    return trilinear(float(p[0]), float(p[m_dx]), float(p[m_dy]), float(p[m_dx + m_dy]), float(p[m_dz]),
                     float(p[m_dx + m_dz]), float(p[m_dy + m_dz]), float(p[m_dx + m_dy + m_dz]), c.fx, c.fy, c.fz);
  }

  // out[i] = the sample at o + t·d, t = t0 + (float(k0 + i) + 0.5)·step, for i < n ≤
  // kSampleRunMax; out holds kSampleRunCapacity floats. With SIMD where the CPU has it, the same
  // values bit for bit.
  TILECAST_HOT void run(Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n, float* out) const {
    if (m_run) {
      const float ov[3] = {o.x, o.y, o.z}, dv[3] = {d.x, d.y, d.z};
      m_run(m_view, ov, dv, t0, step, std::int32_t(k0), n, out);
      return;
    }
    runScalar(*this, o, d, t0, step, k0, n, out);
  }
  // Samples of such a run, among them every one whose cell `cells` marks visible, as
  // SampleVisibleRunFn lists them (with SIMD where the CPU has it, the same values bit for bit).
  TILECAST_HOT int runVisible(const VoxelCells& cells, Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n,
                              std::int32_t* idx, float* out) const {
    if (m_runVisible) {
      const float ov[3] = {o.x, o.y, o.z}, dv[3] = {d.x, d.y, d.z};
      return m_runVisible(m_view, cells.view(), ov, dv, t0, step, std::int32_t(k0), n, idx, out);
    }
    return runVisibleScalar(*this, m_cells, cells, o, d, t0, step, k0, n, idx, out);
  }

  // (gx, gy, gz)[i] = gradient(xs[i], ys[i], zs[i]) for i < n ≤ kSampleRunMax; every array holds
  // kSampleRunCapacity floats (the tail of xs, ys and zs is overwritten). With SIMD where the CPU
  // has it.
  TILECAST_HOT void gradients(float* xs, float* ys, float* zs, int n, float* gx, float* gy, float* gz) const {
    if (!m_gradientRun) {
      gradientsScalar(*this, xs, ys, zs, n, gx, gy, gz);
      return;
    }
    for (int i = n; i < n + 16; ++i) xs[i] = ys[i] = zs[i] = 0.f;  // lanes past the run read defined values
    // The points that are not interior, one at a time.
    for (std::uint32_t edge = m_gradientRun(m_view, xs, ys, zs, n, gx, gy, gz); edge != 0; edge &= edge - 1) {
      const int i = std::countr_zero(edge);
      const Vec3f g = centralGradient(*this, xs[i], ys[i], zs[i]);
      gx[i] = g.x, gy[i] = g.y, gz[i] = g.z;
    }
  }
  // A run's samples, as run() gives them, and their gradients, as gradients() gives them (arrays
  // of kSampleRunCapacity floats): with SIMD where the CPU has it, from one read of the voxels.
  TILECAST_HOT void valuesAndGradients(Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n, float* out,
                                       float* gx, float* gy, float* gz) const {
    if (!m_valueGradientRun) {
      valuesAndGradientsScalar(*this, o, d, t0, step, k0, n, out, gx, gy, gz);
      return;
    }
    const float ov[3] = {o.x, o.y, o.z}, dv[3] = {d.x, d.y, d.z};
    // The points that are not interior, one at a time.
    for (std::uint32_t edge = m_valueGradientRun(m_view, ov, dv, t0, step, std::int32_t(k0), n, out, gx, gy, gz);
         edge != 0; edge &= edge - 1) {
      const int i = std::countr_zero(edge);
      valueAndGradientAt(*this, runPoint(o, d, t0, step, k0 + i), i, out, gx, gy, gz);
    }
  }
  // The shading kernel of the chosen instruction set, or nullptr.
  ShadeRunFn shadeKernel() const { return m_shadeRun; }
  // The packet kernel (PacketAdvanceFn) of the chosen instruction set, or nullptr; the volume as
  // the kernels read it.
  PacketAdvanceFn packetKernel() const { return m_packet; }
  ShadeLitRunFn shadeLitKernel() const { return m_shadeLitRun; }
  const LinearVolumeView& kernelView() const { return m_view; }

  TILECAST_HOT Vec3f gradient(float x, float y, float z) const {
    if (!m_cells.interior(x, y, z)) return centralGradient(*this, x, y, z);
    const CellLocator::Cell c = m_cells.locate(x, y, z);
    const T* p = m_data + c.i + c.j * m_sy + c.k * m_sz;
    return cellGradient([&](int a, int b, int k) __attribute__((always_inline)) { return float(p[a + b * m_sy + k * m_sz]); },
                        c.fx, c.fy, c.fz);
  }

 private:
  const T* m_data = nullptr;
  CellLocator m_cells;
  std::int64_t m_nx = 0, m_ny = 0, m_nz = 0;
  std::int64_t m_sy = 0, m_sz = 0;
  std::int64_t m_dx = 0, m_dy = 0, m_dz = 0;
  SampleRunFn m_run = nullptr;
  GradientRunFn m_gradientRun = nullptr;
  ShadeRunFn m_shadeRun = nullptr;
  SampleVisibleRunFn m_runVisible = nullptr;
  PacketAdvanceFn m_packet = nullptr;
  ShadeLitRunFn m_shadeLitRun = nullptr;
  ValueGradientRunFn m_valueGradientRun = nullptr;
  LinearVolumeView m_view;
};

// The same reconstruction as Sampler<T>, bit for bit, over the blocked layout.
template <class T> class BlockedSampler {
 public:
  BlockedSampler(const BlockedVoxels<T>& voxels, const Grid& grid)
      : m_data(voxels.data()), m_tx(voxels.table(0)), m_ty(voxels.table(1)), m_tz(voxels.table(2)),
        m_cells(grid.dims) {}

  TILECAST_HOT float sample(float x, float y, float z) const {
    const CellLocator::Cell c = m_cells.locate(x, y, z);
    const std::int64_t x0 = m_tx[c.i], x1 = m_tx[c.i + 1];
    const std::int64_t y0 = m_ty[c.j], y1 = m_ty[c.j + 1];
    const std::int64_t z0 = m_tz[c.k], z1 = m_tz[c.k + 1];
    const T* p = m_data;
    return trilinear(float(p[x0 + y0 + z0]), float(p[x1 + y0 + z0]), float(p[x0 + y1 + z0]),
                     float(p[x1 + y1 + z0]), float(p[x0 + y0 + z1]), float(p[x1 + y0 + z1]),
                     float(p[x0 + y1 + z1]), float(p[x1 + y1 + z1]), c.fx, c.fy, c.fz);
  }

  TILECAST_HOT void run(Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n, float* out) const {
    runScalar(*this, o, d, t0, step, k0, n, out);
  }
  TILECAST_HOT int runVisible(const VoxelCells& cells, Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n,
                              std::int32_t* idx, float* out) const {
    return runVisibleScalar(*this, m_cells, cells, o, d, t0, step, k0, n, idx, out);
  }
  TILECAST_HOT void gradients(float* xs, float* ys, float* zs, int n, float* gx, float* gy, float* gz) const {
    gradientsScalar(*this, xs, ys, zs, n, gx, gy, gz);
  }
  TILECAST_HOT void valuesAndGradients(Vec3f o, Vec3f d, float t0, float step, std::int64_t k0, int n, float* out,
                                       float* gx, float* gy, float* gz) const {
    valuesAndGradientsScalar(*this, o, d, t0, step, k0, n, out, gx, gy, gz);
  }
  ShadeRunFn shadeKernel() const { return nullptr; }

  TILECAST_HOT Vec3f gradient(float x, float y, float z) const {
    if (!m_cells.interior(x, y, z)) return centralGradient(*this, x, y, z);
    const CellLocator::Cell c = m_cells.locate(x, y, z);
    return cellGradient(
        [&](int a, int b, int k) __attribute__((always_inline)) {
          return float(m_data[m_tx[c.i + a] + m_ty[c.j + b] + m_tz[c.k + k]]);
        },
        c.fx, c.fy, c.fz);
  }

 private:
  const T* m_data;
  const std::int64_t *m_tx, *m_ty, *m_tz;
  CellLocator m_cells;
};

}  // namespace tilecast::detail
