// Point-sampled compositing of the primary field alone, a packet of rays at a time: one ray per
// vector lane (PacketAdvanceFn), so that the empty cells' leaps, the voxel-cell tests, the values
// and the opacities of several rays share instructions. The samples with opacity 0 are never
// composited, here as in CompositeIntegrator, and the others go through the same arithmetic in
// the same order, so every pixel is the one tracePixel<CompositeIntegrator<Shade>> gives, bit for
// bit, whatever rays share its packet.
#pragma once

#include <bit>
#include <cstdint>
#include <limits>

#include "render/integrators.hpp"
#include "render/sampler.hpp"
#include "render/shading.hpp"

namespace tilecast::detail {

// Whether frames of integrator I and sampler S can go by packets, when the sampler has the kernel.
template <class I, class S> inline constexpr bool kPacketCapable = false;
template <bool Shade, class T> inline constexpr bool kPacketCapable<CompositeIntegrator<Shade>, Sampler<T>> = true;

// Whether a frame goes by packets: where some of its cells are empty. A packet pays for its
// lanes' scattered reads by leaping and skipping together; where every sample is visible (a
// transfer function with no transparent value), the runs along one ray read the volume in order
// and are faster (docs/BENCHMARKS.md §9, "Packets of rays").
inline bool packetsPay(const FrameSetup& f) { return f.empty.enabled() && f.empty.emptyFraction() > 0; }

// What the packet kernel reads of a frame.
inline PacketView packetView(const FrameSetup& f, const LinearVolumeView& volume) {
  PacketView v;
  v.volume = volume;
  if (f.empty.enabled()) {
    const CellGrid& g = f.empty.grid();
    v.leap = f.empty.leapCodes();
    v.cellSize = g.size;
    v.cellInvSize = g.invSize;
    for (int a = 0; a < 3; ++a) v.cells[a] = std::int32_t(g.n[a]);
  }
  if (f.voxelCells) v.voxelCells = f.voxelCells->view();
  v.tfEntries = &f.table.rawEntries()->r;
  v.tfLo = f.table.lo();
  v.tfScale = f.table.scale();
  v.tfLast = float(TfTable::kEntries - 1);
  v.step = f.stepMm;
  v.invStep = 1.f / f.stepMm;
  v.stopBelow = 0.9f * f.ertTransmission;
  return v;
}

// out[j] = tracePixel<CompositeIntegrator<Shade>>(f, sampler, rays[j]) for j < n ≤ kPacketMax;
// the sampler has a packet kernel.
//
// The kernel logs each lane's visible samples in order; they are composited here with exactly
// Accumulator::add's arithmetic, up to the sample where the ray's transmission ends it (the
// kernel's float estimate only stops a lane after that). A ray's transmission, and so where it
// ends, depends on the opacities alone, and its colour sums only need each sample's term added
// in order: so the terms are kept, shaded a vector's worth at a time, and added in the order
// they were taken.
template <bool Shade, class T>
void tracePacket(const FrameSetup& f, const Sampler<T>& sampler, const PacketView& view, const Ray* rays, int n,
                 PixelResult* out) {
  TILECAST_DCHECK(sampler.packetKernel() && n <= kPacketMax);
  PacketLanes L;
  Segments seg[kPacketMax];
  Accumulator acc[kPacketMax];
  Vec3f light[kPacketMax];
  bool marched[kPacketMax] = {};
  std::int32_t taken[kPacketMax] = {};
  for (int j = 0; j < kPacketMax; ++j) {
    L.ox[j] = L.oy[j] = L.oz[j] = L.dx[j] = L.dy[j] = L.dz[j] = 0.f;
    L.invDx[j] = L.invDy[j] = L.invDz[j] = L.t0[j] = L.lastT[j] = 0.f;
    L.k[j] = L.count[j] = L.runEnd[j] = L.taken[j] = 0;
    L.transmission[j] = 1.f;
  }
  for (int j = 0; j < n; ++j) {
    out[j] = PixelResult{};
    // The ray's set-up as tracePixel does it.
    const Ray vray = voxelRay(f, rays[j]);
    const Interval in = sampledInterval(f, vray);
    if (in.empty()) continue;
    const Vec3 entry = vray.origin + vray.dir * in.t0;
    seg[j] = makeSegments({0.0, in.t1 - in.t0}, f.stepMm);
    if (seg[j].count > std::numeric_limits<std::int32_t>::max()) {  // past the kernel's counter: one at a time
      out[j] = tracePixel<CompositeIntegrator<Shade>>(f, sampler, rays[j]);
      continue;
    }
    marched[j] = true;
    L.ox[j] = float(entry.x), L.oy[j] = float(entry.y), L.oz[j] = float(entry.z);
    L.dx[j] = float(vray.dir.x), L.dy[j] = float(vray.dir.y), L.dz[j] = float(vray.dir.z);
    L.invDx[j] = L.dx[j] != 0.f ? 1.f / L.dx[j] : 0.f;
    L.invDy[j] = L.dy[j] != 0.f ? 1.f / L.dy[j] : 0.f;
    L.invDz[j] = L.dz[j] != 0.f ? 1.f / L.dz[j] : 0.f;
    L.t0[j] = seg[j].t0;
    L.lastT[j] = seg[j].tAt(seg[j].count - 1);
    L.count[j] = std::int32_t(seg[j].count);
    light[j] = {float(-rays[j].dir.x), float(-rays[j].dir.y), float(-rays[j].dir.z)};
  }
  // The terms not yet added: lane, weight tr·α and colour (shaded when added), and for shading
  // the sample's position; at most kSampleRunMax wait.
  static_assert(2 * kPacketMax <= kSampleRunMax);
  int lane[kSampleRunMax], m = 0;
  float w[kSampleRunMax], r[kSampleRunCapacity], g[kSampleRunCapacity], b[kSampleRunCapacity];
  float xs[kSampleRunCapacity], ys[kSampleRunCapacity], zs[kSampleRunCapacity];
  // Shading as RayMarch::shadeAll does it, a vector at a time where the CPU has the
  // instructions, with each term's own light: bit for bit shadeColour.
  const ShadeLitRunFn shadeKernel = f.shininessPower >= 0 ? sampler.shadeLitKernel() : nullptr;
  const ShadeParams params = shadeParamsOf(f, {0.f, 0.f, 0.f});  // each term's light instead
  auto addTerms = [&] {
    if constexpr (Shade) {
      float gx[kSampleRunCapacity], gy[kSampleRunCapacity], gz[kSampleRunCapacity];
      sampler.gradients(xs, ys, zs, m, gx, gy, gz);
      if (shadeKernel) {
        float lx[kSampleRunCapacity], ly[kSampleRunCapacity], lz[kSampleRunCapacity];
        for (int q = 0; q < m; ++q) {
          const Vec3f& l = light[lane[q]];
          lx[q] = l.x, ly[q] = l.y, lz[q] = l.z;
        }
        shadeKernel(params, lx, ly, lz, gx, gy, gz, m, r, g, b);
      } else {
        for (int q = 0; q < m; ++q) {
          const Vec3f c = shadeColour(f, {r[q], g[q], b[q]}, {gx[q], gy[q], gz[q]}, light[lane[q]]);
          r[q] = c.x, g[q] = c.y, b[q] = c.z;
        }
      }
    }
    for (int q = 0; q < m; ++q) {
      Accumulator& a = acc[lane[q]];
      a.r += w[q] * r[q];
      a.g += w[q] * g[q];
      a.b += w[q] * b[q];
    }
    m = 0;
  };
  const PacketAdvanceFn advance = sampler.packetKernel();
  const double ert = double(f.ertTransmission);
  static_assert(kPacketMax < 32);
  std::uint32_t going = (1u << n) - 1;  // the lanes whose ray has not ended
  for (;;) {
    const int turns = advance(view, L);
    for (int t = 0; t < turns; ++t) {
      if (m > kSampleRunMax - kPacketMax) addTerms();
      for (std::uint32_t lanes = L.logVisible[t] & going; lanes != 0; lanes &= lanes - 1) {
        const int j = std::countr_zero(lanes);
        const std::int64_t k = L.logK[t][j];
        TfEntry e = f.table.lookup(L.logValue[t][j]);
        if (k + 1 == seg[j].count) e.alpha = rescaleAlpha(e.alpha, seg[j].lastLen / seg[j].step);
        if (!(e.alpha > 0.f)) continue;
        // Accumulator::add, its colour deferred.
        Accumulator& a = acc[j];
        bool ends;  // opaque enough: the ray ends here, taking the rest
        lane[m] = j, w[m] = Accumulator::weigh(a.tr, e.alpha, ert, ends), r[m] = e.r, g[m] = e.g, b[m] = e.b;
        if constexpr (Shade) {
          const float tk = seg[j].tAt(k);
          xs[m] = L.ox[j] + tk * L.dx[j], ys[m] = L.oy[j] + tk * L.dy[j], zs[m] = L.oz[j] + tk * L.dz[j];
        }
        ++m;
        if (ends) {
          going &= ~(1u << j);
          taken[j] = L.logTaken[t][j];
          L.k[j] = L.count[j];
        }
      }
    }
    if (turns < kPacketLogTurns) break;  // every lane is done
  }
  if (m > 0) addTerms();
  for (int j = 0; j < n; ++j) {
    if (!marched[j]) continue;
    const bool ended = !(going & (1u << j));
    out[j] = acc[j].result(std::uint32_t(ended ? taken[j] : L.taken[j]));
    out[j].hit = true;
  }
}

}  // namespace tilecast::detail
