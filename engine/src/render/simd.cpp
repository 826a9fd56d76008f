// The sample loop's vector kernels, compiled once per instruction set by Highway's foreach_target
// and chosen at run time: SampleRun (trilinear values along a ray), SampleVisibleRun (those of
// them whose voxel cells may be visible), GradientRun (central differences) and ShadeRun
// (Blinn–Phong). Each mirrors the scalar code (Sampler<T>::sample,
// cellGradient, shadeColour) operation by operation, in the same order, so every target gives the
// scalar values bit for bit. The build uses -ffp-contract=off: a fused multiply-add would round
// differently.
//
// Reads: each of a cell's x-edges is one 32-bit gather holding the edge's two voxels (two
// adjacent 16-bit voxels; for 8-bit voxels the word that ends with them, or the volume's first
// word). The edge's first voxel is at most the second-to-last of its row, so no gather reads past
// the volume.

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <algorithm>
#include <cmath>

#include "render/simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace tilecast::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

// The two voxels of the x-edges starting at voxel index `at`, as floats.
template <class T> HWY_INLINE void edge(const LinearVolumeView& v, VI at, VF& first, VF& second) {
  const DF df;
  const DI di;
  const DU du;
  if constexpr (std::is_same_v<T, float>) {
    const float* base = reinterpret_cast<const float*>(v.data);
    first = hn::GatherIndex(df, base, at);
    second = hn::GatherIndex(df, base, hn::Add(at, hn::Set(di, 1)));
  } else if constexpr (std::is_same_v<T, std::int16_t>) {
    const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(v.data), hn::ShiftLeft<1>(at));
    first = hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(w)));
    second = hn::ConvertTo(df, hn::ShiftRight<16>(w));
  } else if constexpr (std::is_same_v<T, std::uint16_t>) {
    const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(v.data), hn::ShiftLeft<1>(at));
    const VI low = hn::Set(di, 0xFFFF);
    first = hn::ConvertTo(df, hn::And(w, low));
    second = hn::ConvertTo(df, hn::And(hn::ShiftRight<16>(w), low));
  } else {
    static_assert(std::is_same_v<T, std::uint8_t>);
    // The word [at − 2, at + 2), or the first word for at < 2, shifted so that voxel `at` is its low byte.
    const VI from = hn::Max(hn::Sub(at, hn::Set(di, 2)), hn::Zero(di));
    const auto w = hn::BitCast(du, hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(v.data), from));
    const auto shifted = hn::Shr(w, hn::BitCast(du, hn::ShiftLeft<3>(hn::Sub(at, from))));
    const auto byte = hn::Set(du, 0xFF);
    first = hn::ConvertTo(df, hn::BitCast(di, hn::And(shifted, byte)));
    second = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(shifted), byte)));
  }
}

// One coordinate: clamped to [0, max] (NaN to 0), its cell index and fraction, as CellLocator::locate.
HWY_INLINE void locate(VF x, float max, std::int32_t last, VI& cell, VF& frac) {
  const DF df;
  const DI di;
  const VF zero = hn::Zero(df), hi = hn::Set(df, max);
  x = hn::IfThenElse(hn::Gt(x, zero), x, zero);
  x = hn::IfThenElse(hn::Lt(x, hi), x, hi);
  cell = hn::Min(hn::ConvertTo(di, x), hn::Set(di, last));
  frac = hn::Sub(x, hn::ConvertTo(df, cell));
}

HWY_INLINE VF lerp(VF a, VF b, VF f) { return hn::Add(a, hn::Mul(f, hn::Sub(b, a))); }

// The cells and fractions of points o + t·d, as CellLocator::locate gives them.
struct Located {
  VI ci, cj, ck;
  VF fx, fy, fz;
};
HWY_INLINE Located locateAt(const LinearVolumeView& v, const float* o, const float* d, VF t) {
  const DF df;
  Located c;
  locate(hn::Add(hn::Set(df, o[0]), hn::Mul(t, hn::Set(df, d[0]))), v.max[0], v.last[0], c.ci, c.fx);
  locate(hn::Add(hn::Set(df, o[1]), hn::Mul(t, hn::Set(df, d[1]))), v.max[1], v.last[1], c.cj, c.fy);
  locate(hn::Add(hn::Set(df, o[2]), hn::Mul(t, hn::Set(df, d[2]))), v.max[2], v.last[2], c.ck, c.fz);
  return c;
}

// The samples' parameters t = t0 + (float(k) + 0.5)·step for sample indices k.
HWY_INLINE VF sampleT(VI k, float t0, float step) {
  const DF df;
  return hn::Add(hn::Set(df, t0), hn::Mul(hn::Add(hn::ConvertTo(df, k), hn::Set(df, 0.5f)), hn::Set(df, step)));
}

// The trilinear samples in located cells.
template <class T> HWY_INLINE VF trilinearAt(const LinearVolumeView& v, const Located& c) {
  const DI di;
  const VI dy = hn::Set(di, v.dy), dz = hn::Set(di, v.dz);
  // The volume is smaller than 2^30 voxels, so these indices fit in 32 bits.
  const VI at = hn::Add(c.ci, hn::Add(hn::Mul(c.cj, hn::Set(di, v.sy)), hn::Mul(c.ck, hn::Set(di, v.sz))));
  VF c000, c100, c010, c110, c001, c101, c011, c111;
  edge<T>(v, at, c000, c100);
  edge<T>(v, hn::Add(at, dy), c010, c110);
  edge<T>(v, hn::Add(at, dz), c001, c101);
  edge<T>(v, hn::Add(at, hn::Add(dy, dz)), c011, c111);
  const VF c00 = lerp(c000, c100, c.fx), c10 = lerp(c010, c110, c.fx);
  const VF c01 = lerp(c001, c101, c.fx), c11 = lerp(c011, c111, c.fx);
  const VF c0 = lerp(c00, c10, c.fy), c1 = lerp(c01, c11, c.fy);
  return lerp(c0, c1, c.fz);
}

template <class T>
void SampleRunT(const LinearVolumeView& v, const float* o, const float* d, float t0, float step, std::int32_t k0,
                std::int32_t n, float* HWY_RESTRICT out) {
  const DF df;
  const DI di;
  const std::int32_t lanes = std::int32_t(hn::Lanes(df));
  for (std::int32_t i = 0; i < n; i += lanes)
    hn::StoreU(trilinearAt<T>(v, locateAt(v, o, d, sampleT(hn::Iota(di, k0 + i), t0, step))), df, out + i);
}

// The samples of the run whose cells may be visible, a vector at a time: a vector of samples
// none of whose cells is visible is left out whole (testing lanes one by one costs more than
// their values: the bit gathers' latency, and branches on every lane).
template <class T>
std::int32_t SampleVisibleRunT(const LinearVolumeView& v, const VoxelCellView& cells, const float* o, const float* d,
                               float t0, float step, std::int32_t k0, std::int32_t n, std::int32_t* HWY_RESTRICT idx,
                               float* HWY_RESTRICT out) {
  const DF df;
  const DI di;
  const DU du;
  const std::int32_t lanes = std::int32_t(hn::Lanes(df));
  const VI rowWords = hn::Set(di, cells.rowWords), sliceWords = hn::Set(di, cells.sliceWords);
  const auto* words = reinterpret_cast<const std::int32_t*>(cells.words);
  std::int32_t q = 0;
  for (std::int32_t i = 0; i < n; i += lanes) {
    const Located c = locateAt(v, o, d, sampleT(hn::Iota(di, k0 + i), t0, step));
    const VI word = hn::Add(hn::ShiftRight<5>(c.ci), hn::Add(hn::Mul(c.cj, rowWords), hn::Mul(c.ck, sliceWords)));
    const auto w = hn::BitCast(du, hn::GatherIndex(di, words, word));
    const auto bit = hn::And(hn::Shr(w, hn::BitCast(du, hn::And(c.ci, hn::Set(di, 31)))), hn::Set(du, 1));
    if (hn::AllFalse(du, hn::And(hn::Ne(bit, hn::Zero(du)), hn::FirstN(du, std::size_t(n - i))))) continue;
    hn::StoreU(hn::Iota(di, i), di, idx + q);
    hn::StoreU(trilinearAt<T>(v, c), df, out + q);
    q += std::min(lanes, n - i);
  }
  return q;
}

// Bit i for lane i of mask m (a vector has at most 16 lanes).
template <class D> HWY_INLINE std::uint32_t laneBits(D d, hn::Mask<D> m) {
  std::uint8_t bits[8] = {};
  hn::StoreMaskBits(d, m, bits);
  return std::uint32_t(bits[0]) | std::uint32_t(bits[1]) << 8;
}

// A packet of rays, a lane each: see PacketAdvanceFn. kPacketMax lanes make one vector or
// several, stepped side by side. Each turn, every lane that is not done takes one step: a leap
// over an empty cube, or one sample. A lane's next sample never waits for this one's value (only
// the macrocell's code, read where the lane enters a new cube, decides where it goes), so the
// reads of consecutive turns overlap.
template <class T> std::int32_t PacketAdvanceT(const PacketView& v, PacketLanes& L) {
  const DF df;
  const DI di;
  const DU du;
  using MI = hn::Mask<DI>;
  constexpr std::size_t kLanes = hn::MaxLanes(DF());
  constexpr int V = int(kPacketMax / kLanes);
  static_assert(V >= 1 && V * kLanes == kPacketMax);
  const VI one = hn::Set(di, 1), zeroI = hn::Zero(di);
  const VF half = hn::Set(df, 0.5f), step = hn::Set(df, v.step), zero = hn::Zero(df), oneF = hn::Set(df, 1.f);
  const VF cellInv = hn::Set(df, v.cellInvSize), invStep = hn::Set(df, v.invStep), stopBelow = hn::Set(df, v.stopBelow);
  const VI cellSize = hn::Set(di, v.cellSize), nx = hn::Set(di, v.cells[0]), ny = hn::Set(di, v.cells[1]);
  const VI rowWords = hn::Set(di, v.voxelCells.rowWords), sliceWords = hn::Set(di, v.voxelCells.sliceWords);
  const VF tfLo = hn::Set(df, v.tfLo), tfScale = hn::Set(df, v.tfScale), tfTop = hn::Set(df, v.tfLast);
  const auto* words = reinterpret_cast<const std::int32_t*>(v.voxelCells.words);
  const auto* leap = reinterpret_cast<const std::int32_t*>(v.leap);
  // CellGrid::indexOf.
  auto cellIndex = [&](VF x, std::int32_t n) HWY_ATTR {
    const VF shifted = hn::Add(x, half);
    const VF clamped = hn::IfThenElse(hn::Gt(shifted, zero), shifted, zero);  // NaN: cell 0
    return hn::Min(hn::ConvertTo(di, hn::Mul(clamped, cellInv)), hn::Set(di, n - 1));
  };
  // Where the ray leaves the cube of cells less than `reach` from cell c of an axis (+∞ on an
  // axis it runs parallel to): the face reach cells on, or reach − 1 cells back, as it goes.
  auto cubeExit = [&](VI c, VI reach, VF o, VF d, VF invD) HWY_ATTR {
    const auto up = hn::RebindMask(di, hn::Gt(d, zero));
    const VI face = hn::IfThenElse(up, hn::Add(c, reach), hn::Sub(hn::Add(c, one), reach));
    const VF t = hn::Mul(hn::Sub(hn::Sub(hn::ConvertTo(df, hn::Mul(face, cellSize)), half), o), invD);
    return hn::IfThenElse(hn::Eq(d, zero), hn::Set(df, HUGE_VALF), t);
  };
  VI k[V], taken[V], runEnd[V];
  VF tr[V];
  for (int p = 0; p < V; ++p) {
    k[p] = hn::Load(di, L.k + p * kLanes);
    taken[p] = hn::Load(di, L.taken + p * kLanes);
    runEnd[p] = hn::Load(di, L.runEnd + p * kLanes);
    tr[p] = hn::Load(df, L.transmission + p * kLanes);
  }
  std::int32_t logged = 0;
  bool anyPending = true;
  while (anyPending && logged < kPacketLogTurns) {
    anyPending = false;
    std::uint32_t visibleLanes = 0;
    for (int p = 0; p < V; ++p) {
      const std::size_t at = std::size_t(p) * kLanes;
      const VF ox = hn::Load(df, L.ox + at), oy = hn::Load(df, L.oy + at), oz = hn::Load(df, L.oz + at);
      const VF dx = hn::Load(df, L.dx + at), dy = hn::Load(df, L.dy + at), dz = hn::Load(df, L.dz + at);
      const VF t0 = hn::Load(df, L.t0 + at), lastT = hn::Load(df, L.lastT + at);
      const VI count = hn::Load(di, L.count + at);
      const MI pending = hn::Lt(k[p], count);
      const VI next = hn::Add(k[p], one);
      const VF tRegular = hn::Add(t0, hn::Mul(hn::Add(hn::ConvertTo(df, k[p]), half), step));
      const VF t = hn::IfThenElse(hn::RebindMask(df, hn::Lt(next, count)), tRegular, lastT);
      const VF px = hn::Add(ox, hn::Mul(t, dx)), py = hn::Add(oy, hn::Mul(t, dy)), pz = hn::Add(oz, hn::Mul(t, dz));
      MI sample = pending;
      if (leap) {
        // Lanes entering a new cube read its cell's code: an empty cube is leapt over to the first
        // sample at or after its exit (Segments::firstSampleFrom; the samples before it are in
        // the cube, and so is sample k); the samples of a cube that is not empty are all taken.
        const MI enter = hn::AndNot(hn::Lt(k[p], runEnd[p]), pending);
        if (!hn::AllFalse(di, enter)) {
          const VI ci = cellIndex(px, v.cells[0]), cj = cellIndex(py, v.cells[1]), ck = cellIndex(pz, v.cells[2]);
          const VI cell = hn::Add(ci, hn::Mul(nx, hn::Add(cj, hn::Mul(ny, ck))));
          const VI code = hn::And(hn::GatherOffset(di, leap, hn::IfThenElseZero(enter, cell)), hn::Set(di, 0xFF));
          const VI reach = hn::And(code, hn::Set(di, 127));
          const VF invDx = hn::Load(df, L.invDx + at), invDy = hn::Load(df, L.invDy + at), invDz = hn::Load(df, L.invDz + at);
          const VF exit = hn::Min(cubeExit(ci, reach, ox, dx, invDx),
                                  hn::Min(cubeExit(cj, reach, oy, dy, invDy), cubeExit(ck, reach, oz, dz, invDz)));
          const VF kf = hn::Ceil(hn::Sub(hn::Mul(hn::Sub(exit, t0), invStep), half));
          const VI inside = hn::IfThenElse(hn::RebindMask(di, hn::Gt(kf, zero)), hn::ConvertTo(di, kf), zeroI);
          const VI atEnd = hn::IfThenElse(hn::RebindMask(di, hn::Ge(lastT, exit)), hn::Sub(count, one), count);
          VI beyond = hn::IfThenElse(hn::RebindMask(di, hn::Lt(kf, hn::ConvertTo(df, hn::Sub(count, one)))), inside, atEnd);
          beyond = hn::IfThenElse(hn::RebindMask(di, hn::Eq(exit, exit)), hn::Max(beyond, next), next);
          const MI empty = hn::And(enter, hn::Ne(hn::And(code, hn::Set(di, 128)), zeroI));
          k[p] = hn::IfThenElse(empty, beyond, k[p]);
          runEnd[p] = hn::IfThenElse(hn::AndNot(empty, enter), beyond, runEnd[p]);
          sample = hn::AndNot(empty, pending);
        }
      }
      taken[p] = hn::Add(taken[p], hn::IfThenElseZero(sample, one));
      const VI sampled = k[p];
      MI visible = hn::FirstN(di, 0);
      if (!hn::AllFalse(di, sample)) {
        Located c;
        locate(px, v.volume.max[0], v.volume.last[0], c.ci, c.fx);
        locate(py, v.volume.max[1], v.volume.last[1], c.cj, c.fy);
        locate(pz, v.volume.max[2], v.volume.last[2], c.ck, c.fz);
        MI look = sample;
        if (words) {
          const VI word = hn::Add(hn::ShiftRight<5>(c.ci), hn::Add(hn::Mul(c.cj, rowWords), hn::Mul(c.ck, sliceWords)));
          const auto w = hn::BitCast(du, hn::GatherIndex(di, words, hn::IfThenElseZero(sample, word)));
          const auto bit = hn::And(hn::Shr(w, hn::BitCast(du, hn::And(c.ci, hn::Set(di, 31)))), hn::Set(du, 1));
          look = hn::And(sample, hn::RebindMask(di, hn::Ne(bit, hn::Zero(du))));
        }
        // The values and opacities, where some lane's voxel cell may be visible.
        if (!hn::AllFalse(di, look)) {
          const VF s = trilinearAt<T>(v.volume, c);
          // The opacity as TfTable::lookup gives it: position(), then entries i and i + 1.
          const VF x = hn::Mul(hn::Sub(s, tfLo), tfScale);
          const VF u = hn::IfThenElse(hn::Ge(x, zero), hn::IfThenElse(hn::Lt(x, tfTop), x, tfTop),
                                      hn::IfThenElse(hn::Lt(x, zero), zero, hn::Set(df, -1.f)));
          const VI i = hn::ConvertTo(di, u);
          const VF f = hn::Sub(u, hn::ConvertTo(df, i));
          const VI entry = hn::IfThenElseZero(look, hn::Add(hn::ShiftLeft<2>(hn::Add(i, one)), hn::Set(di, 3)));
          const VF a = hn::GatherIndex(df, v.tfEntries, entry);
          const VF b = hn::GatherIndex(df, v.tfEntries, hn::Add(entry, hn::Set(di, 4)));
          const VF alpha = hn::Add(a, hn::Mul(f, hn::Sub(b, a)));
          visible = hn::And(look, hn::RebindMask(di, hn::Gt(alpha, zero)));
          hn::Store(s, df, L.logValue[logged] + at);
          tr[p] = hn::IfThenElse(hn::RebindMask(df, visible), hn::Mul(tr[p], hn::Sub(oneF, alpha)), tr[p]);
        }
        // Sampled lanes go on to their next sample; those surely ended stop.
        const MI stop = hn::And(visible, hn::RebindMask(di, hn::Lt(tr[p], stopBelow)));
        k[p] = hn::IfThenElse(stop, count, hn::IfThenElse(sample, next, k[p]));
        visibleLanes |= laneBits(di, visible) << at;
      }
      hn::Store(sampled, di, L.logK[logged] + at);
      hn::Store(taken[p], di, L.logTaken[logged] + at);
      anyPending = anyPending || !hn::AllFalse(di, hn::Lt(k[p], count));
    }
    L.logVisible[logged] = visibleLanes;
    logged += visibleLanes != 0 ? 1 : 0;
  }
  for (int p = 0; p < V; ++p) {
    const std::size_t at = std::size_t(p) * kLanes;
    hn::Store(k[p], di, L.k + at);
    hn::Store(taken[p], di, L.taken + at);
    hn::Store(runEnd[p], di, L.runEnd + at);
    hn::Store(tr[p], df, L.transmission + at);
  }
  return logged;
}

// Central-difference gradients at points (x, y, z), as cellGradient: the difference of the
// voxels one apart along each axis, interpolated trilinearly; with `value`, also the trilinear
// sample there, from the cell's own eight voxels among those read, as trilinearAt gives it. Lanes
// whose point is not interior (where the scalar code clamps) read a clamped cell's voxels; the
// caller recomputes them.
template <class T>
HWY_INLINE void gradientAt(const LinearVolumeView& v, VF x, VF y, VF z, VF& gx, VF& gy, VF& gz, VF* value) {
  const DF df;
  const DI di;
  const VI one = hn::Set(di, 1), sy = hn::Set(di, v.sy), sz = hn::Set(di, v.sz);
  const VF halfF = hn::Set(df, 0.5f);
  // A coordinate's cell, kept 1 … dims − 3 so that every voxel read is in the volume.
  auto cellOf = [&](VF p, std::int32_t inner, VI& c, VF& frac) HWY_ATTR {
    c = hn::Min(hn::Max(hn::ConvertTo(di, hn::Max(p, hn::Zero(df))), one), hn::Set(di, inner));
    frac = hn::Sub(p, hn::ConvertTo(df, c));
  };
  VI ci, cj, ck;
  VF fx, fy, fz;
  cellOf(x, v.last[0] - 1, ci, fx);
  cellOf(y, v.last[1] - 1, cj, fy);
  cellOf(z, v.last[2] - 1, ck, fz);
  const VI at = hn::Add(ci, hn::Add(hn::Mul(cj, sy), hn::Mul(ck, sz)));
  // row(b, c): the voxels x = −1 … 2 of the row at y + b, z + c (m1, p0, p1, p2). Bytes are read
  // as one word: half the gathers. (Two 64-bit gathers for a vector of 16-bit rows were slower than
  // the two 32-bit ones: BENCHMARKS §9.)
  auto row = [&](std::int32_t b, std::int32_t c, VF& m1, VF& p0, VF& p1, VF& p2) HWY_ATTR {
    const VI r = hn::Add(at, hn::Set(di, b * v.sy + c * v.sz));
    if constexpr (std::is_same_v<T, std::uint8_t>) {
      const VI w = hn::GatherOffset(di, reinterpret_cast<const std::int32_t*>(v.data), hn::Sub(r, one));
      const VI byte = hn::Set(di, 0xFF);
      m1 = hn::ConvertTo(df, hn::And(w, byte));
      p0 = hn::ConvertTo(df, hn::And(hn::ShiftRight<8>(w), byte));
      p1 = hn::ConvertTo(df, hn::And(hn::ShiftRight<16>(w), byte));
      p2 = hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<24>(hn::BitCast(DU(), w))));
    } else {
      edge<T>(v, hn::Sub(r, one), m1, p0);
      edge<T>(v, hn::Add(r, one), p1, p2);
    }
  };
  auto pair = [&](std::int32_t b, std::int32_t c, VF& p0, VF& p1) HWY_ATTR {
    edge<T>(v, hn::Add(at, hn::Set(di, b * v.sy + c * v.sz)), p0, p1);
  };
  // v(a, b, c) for a, b, c in 0 … 1, with the x neighbours −1 and 2 of those rows.
  VF m[2][2], x0[2][2], x1[2][2], x2[2][2];
  for (int b = 0; b < 2; ++b)
    for (int c = 0; c < 2; ++c) row(b, c, m[b][c], x0[b][c], x1[b][c], x2[b][c]);
  // The y neighbours −1 and 2 and the z neighbours −1 and 2 of the cell's voxels.
  VF ym[2][2], yp[2][2], zm[2][2], zp[2][2];  // [c][a] for y, [b][a] for z
  for (int c = 0; c < 2; ++c) {
    pair(-1, c, ym[c][0], ym[c][1]);
    pair(2, c, yp[c][0], yp[c][1]);
  }
  for (int b = 0; b < 2; ++b) {
    pair(b, -1, zm[b][0], zm[b][1]);
    pair(b, 2, zp[b][0], zp[b][1]);
  }
  auto vox = [&](int a, int b, int c) HWY_ATTR { return a == 0 ? x0[b][c] : x1[b][c]; };
  auto dx = [&](int a, int b, int c) HWY_ATTR {
    return hn::Mul(halfF, hn::Sub(a == 0 ? x1[b][c] : x2[b][c], a == 0 ? m[b][c] : x0[b][c]));
  };
  auto dy = [&](int a, int b, int c) HWY_ATTR {
    return hn::Mul(halfF, hn::Sub(b == 0 ? vox(a, 1, c) : yp[c][a], b == 0 ? ym[c][a] : vox(a, 0, c)));
  };
  auto dz = [&](int a, int b, int c) HWY_ATTR {
    return hn::Mul(halfF, hn::Sub(c == 0 ? vox(a, b, 1) : zp[b][a], c == 0 ? zm[b][a] : vox(a, b, 0)));
  };
  auto tri = [&](auto&& f) HWY_ATTR {
    const VF c00 = lerp(f(0, 0, 0), f(1, 0, 0), fx), c10 = lerp(f(0, 1, 0), f(1, 1, 0), fx);
    const VF c01 = lerp(f(0, 0, 1), f(1, 0, 1), fx), c11 = lerp(f(0, 1, 1), f(1, 1, 1), fx);
    return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
  };
  gx = tri(dx);
  gy = tri(dy);
  gz = tri(dz);
  if (value) *value = tri(vox);
}

// Whether points are interior, as CellLocator::interior: 1 ≤ x < dims − 2 on every axis (false for
// NaN). The gradient kernels take only volumes of 4 or more a side, where last is dims − 2.
HWY_INLINE hn::Mask<DF> interiorAt(const LinearVolumeView& v, VF x, VF y, VF z) {
  const DF df;
  const VF one = hn::Set(df, 1.f);
  const auto low = hn::And(hn::Ge(x, one), hn::And(hn::Ge(y, one), hn::Ge(z, one)));
  const auto high = hn::And(hn::Lt(x, hn::Set(df, float(v.last[0]))),
                            hn::And(hn::Lt(y, hn::Set(df, float(v.last[1]))), hn::Lt(z, hn::Set(df, float(v.last[2])))));
  return hn::And(low, high);
}

// The bits of the samples i < n.
HWY_INLINE std::uint32_t firstBits(std::uint64_t bits, std::int32_t n) {
  return std::uint32_t(bits & ((std::uint64_t(1) << n) - 1));
}

template <class T>
std::uint32_t GradientRunT(const LinearVolumeView& v, const float* HWY_RESTRICT xs, const float* HWY_RESTRICT ys,
                           const float* HWY_RESTRICT zs, std::int32_t n, float* HWY_RESTRICT gx, float* HWY_RESTRICT gy,
                           float* HWY_RESTRICT gz) {
  const DF df;
  const std::int32_t lanes = std::int32_t(hn::Lanes(df));
  std::uint64_t outside = 0;
  for (std::int32_t i = 0; i < n; i += lanes) {
    const VF px = hn::LoadU(df, xs + i), py = hn::LoadU(df, ys + i), pz = hn::LoadU(df, zs + i);
    VF x, y, z;
    gradientAt<T>(v, px, py, pz, x, y, z, nullptr);
    outside |= std::uint64_t(laneBits(df, hn::Not(interiorAt(v, px, py, pz)))) << i;
    hn::StoreU(x, df, gx + i);
    hn::StoreU(y, df, gy + i);
    hn::StoreU(z, df, gz + i);
  }
  return firstBits(outside, n);
}

// The samples of a run (SampleRunT's points) with their gradients: one read of the voxels for both.
template <class T>
std::uint32_t ValueGradientRunT(const LinearVolumeView& v, const float* o, const float* d, float t0, float step,
                                std::int32_t k0, std::int32_t n, float* HWY_RESTRICT out, float* HWY_RESTRICT gx,
                                float* HWY_RESTRICT gy, float* HWY_RESTRICT gz) {
  const DF df;
  const DI di;
  const std::int32_t lanes = std::int32_t(hn::Lanes(df));
  const VF ox = hn::Set(df, o[0]), oy = hn::Set(df, o[1]), oz = hn::Set(df, o[2]);
  const VF dx = hn::Set(df, d[0]), dy = hn::Set(df, d[1]), dz = hn::Set(df, d[2]);
  std::uint64_t outside = 0;
  for (std::int32_t i = 0; i < n; i += lanes) {
    const VF t = sampleT(hn::Iota(di, k0 + i), t0, step);
    const VF px = hn::Add(ox, hn::Mul(t, dx)), py = hn::Add(oy, hn::Mul(t, dy)), pz = hn::Add(oz, hn::Mul(t, dz));
    VF x, y, z, value;
    gradientAt<T>(v, px, py, pz, x, y, z, &value);
    outside |= std::uint64_t(laneBits(df, hn::Not(interiorAt(v, px, py, pz)))) << i;
    hn::StoreU(value, df, out + i);
    hn::StoreU(x, df, gx + i);
    hn::StoreU(y, df, gy + i);
    hn::StoreU(z, df, gz + i);
  }
  return firstBits(outside, n);
}

// Blinn–Phong with a headlight, as shadeColour for a whole-number shininess: colours r, g, b
// shaded in place by the gradients gx, gy, gz (index space).
// Each sample's light is lx[i], ly[i], lz[i] with kLights, else p.light.
template <bool kLights>
HWY_INLINE void ShadeRunT(const ShadeParams& p, const float* HWY_RESTRICT lx, const float* HWY_RESTRICT ly,
                          const float* HWY_RESTRICT lz, const float* HWY_RESTRICT gx, const float* HWY_RESTRICT gy,
                          const float* HWY_RESTRICT gz, std::int32_t n, float* HWY_RESTRICT r, float* HWY_RESTRICT g,
                          float* HWY_RESTRICT b) {
  const DF df;
  const std::int32_t lanes = std::int32_t(hn::Lanes(df));
  auto s = [&](float x) HWY_ATTR { return hn::Set(df, x); };
  const VF one = s(1.f), zero = hn::Zero(df);
  auto minOf = [](VF x, VF y) HWY_ATTR { return hn::IfThenElse(hn::Lt(x, y), x, y); };
  for (std::int32_t i = 0; i < n; i += lanes) {
    const VF vx = hn::LoadU(df, gx + i), vy = hn::LoadU(df, gy + i), vz = hn::LoadU(df, gz + i);
    auto row = [&](int k) HWY_ATTR {
      return hn::Add(hn::Add(hn::Mul(s(p.m[k][0]), vx), hn::Mul(s(p.m[k][1]), vy)), hn::Mul(s(p.m[k][2]), vz));
    };
    const VF wx = row(0), wy = row(1), wz = row(2);
    const VF len2 = hn::Add(hn::Add(hn::Mul(wx, wx), hn::Mul(wy, wy)), hn::Mul(wz, wz));
    const auto lit = hn::Gt(len2, s(1e-20f));
    const VF inv = hn::Div(one, hn::Sqrt(len2));
    const VF lightX = kLights ? hn::LoadU(df, lx + i) : s(p.light[0]);
    const VF lightY = kLights ? hn::LoadU(df, ly + i) : s(p.light[1]);
    const VF lightZ = kLights ? hn::LoadU(df, lz + i) : s(p.light[2]);
    const VF dot = hn::Add(hn::Add(hn::Mul(wx, lightX), hn::Mul(wy, lightY)), hn::Mul(wz, lightZ));
    const VF ndl = hn::IfThenElse(lit, minOf(hn::Abs(hn::Mul(dot, inv)), one), one);
    VF power = one, x = ndl;
    for (int e = p.power; e > 0; e >>= 1) {
      if (e & 1) power = hn::Mul(power, x);
      x = hn::Mul(x, x);
    }
    const VF spec = hn::IfThenElse(lit, hn::Mul(s(p.ks), power), zero);
    const VF diff = hn::Add(s(p.ka), hn::Mul(s(p.kd), ndl));
    hn::StoreU(minOf(hn::Add(hn::Mul(hn::LoadU(df, r + i), diff), spec), one), df, r + i);
    hn::StoreU(minOf(hn::Add(hn::Mul(hn::LoadU(df, g + i), diff), spec), one), df, g + i);
    hn::StoreU(minOf(hn::Add(hn::Mul(hn::LoadU(df, b + i), diff), spec), one), df, b + i);
  }
}

void ShadeRun(const ShadeParams& p, const float* gx, const float* gy, const float* gz, std::int32_t n, float* r,
              float* g, float* b) {
  ShadeRunT<false>(p, nullptr, nullptr, nullptr, gx, gy, gz, n, r, g, b);
}
void ShadeLitRun(const ShadeParams& p, const float* lx, const float* ly, const float* lz, const float* gx,
                 const float* gy, const float* gz, std::int32_t n, float* r, float* g, float* b) {
  ShadeRunT<true>(p, lx, ly, lz, gx, gy, gz, n, r, g, b);
}

#define TILECAST_RUN_KERNELS(NAME, T)                                                                                  \
  void SampleRun##NAME(const LinearVolumeView& v, const float* o, const float* d, float t0, float step,             \
                       std::int32_t k0, std::int32_t n, float* out) {                                               \
    SampleRunT<T>(v, o, d, t0, step, k0, n, out);                                                                    \
  }                                                                                                                  \
  std::int32_t SampleVisibleRun##NAME(const LinearVolumeView& v, const VoxelCellView& cells, const float* o,        \
                                      const float* d, float t0, float step, std::int32_t k0, std::int32_t n,        \
                                      std::int32_t* idx, float* out) {                                              \
    return SampleVisibleRunT<T>(v, cells, o, d, t0, step, k0, n, idx, out);                                          \
  }                                                                                                                  \
  std::uint32_t GradientRun##NAME(const LinearVolumeView& v, const float* xs, const float* ys, const float* zs,      \
                                  std::int32_t n, float* gx, float* gy, float* gz) {                                \
    return GradientRunT<T>(v, xs, ys, zs, n, gx, gy, gz);                                                            \
  }                                                                                                                  \
  std::uint32_t ValueGradientRun##NAME(const LinearVolumeView& v, const float* o, const float* d, float t0,         \
                                       float step, std::int32_t k0, std::int32_t n, float* out, float* gx, float* gy, \
                                       float* gz) {                                                                 \
    return ValueGradientRunT<T>(v, o, d, t0, step, k0, n, out, gx, gy, gz);                                          \
  }                                                                                                                  \
  std::int32_t PacketAdvance##NAME(const PacketView& v, PacketLanes& lanes) { return PacketAdvanceT<T>(v, lanes); }
TILECAST_RUN_KERNELS(U8, std::uint8_t)
TILECAST_RUN_KERNELS(I16, std::int16_t)
TILECAST_RUN_KERNELS(U16, std::uint16_t)
TILECAST_RUN_KERNELS(F32, float)
#undef TILECAST_RUN_KERNELS

}  // namespace tilecast::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "tilecast/simd.hpp"

namespace tilecast::detail {

HWY_EXPORT(SampleRunU8);
HWY_EXPORT(SampleRunI16);
HWY_EXPORT(SampleRunU16);
HWY_EXPORT(SampleRunF32);
HWY_EXPORT(SampleVisibleRunU8);
HWY_EXPORT(SampleVisibleRunI16);
HWY_EXPORT(SampleVisibleRunU16);
HWY_EXPORT(SampleVisibleRunF32);
HWY_EXPORT(GradientRunU8);
HWY_EXPORT(ValueGradientRunU8);
HWY_EXPORT(GradientRunI16);
HWY_EXPORT(ValueGradientRunI16);
HWY_EXPORT(GradientRunU16);
HWY_EXPORT(ValueGradientRunU16);
HWY_EXPORT(GradientRunF32);
HWY_EXPORT(ValueGradientRunF32);
HWY_EXPORT(ShadeRun);
HWY_EXPORT(ShadeLitRun);
HWY_EXPORT(PacketAdvanceU8);
HWY_EXPORT(PacketAdvanceI16);
HWY_EXPORT(PacketAdvanceU16);
HWY_EXPORT(PacketAdvanceF32);

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct TargetChoice {
  std::mutex mutex;
  bool scalar = false;
  std::int64_t target = 0;  // 0: the best supported
};

TargetChoice& choice();

// The compiled vector targets the CPU supports, best first (Highway's lower bits are the better
// targets), whatever is chosen now (called with the mutex held). Highway's own SCALAR target is
// left out: "scalar" is the plain code, which needs no kernel.
std::vector<std::int64_t> supportedTargets(const TargetChoice& c) {
  hwy::SetSupportedTargetsForTest(0);
  std::vector<std::int64_t> all;
  for (std::int64_t t : hwy::SupportedAndGeneratedTargets())
    if (t != HWY_SCALAR) all.push_back(t);
  hwy::SetSupportedTargetsForTest(c.target);
  return all;
}

// Applies a choice to Highway's dispatch (called with the mutex held).
void apply(TargetChoice& c, const std::string& name) {
  const std::string n = lower(name) == "avx512" ? "avx3" : lower(name);
  if (n == "scalar") {
    c.scalar = true;
    return;
  }
  if (n == "best") {
    c.scalar = false;
    c.target = 0;
  } else {
    std::int64_t found = 0;
    std::string known;
    for (std::int64_t t : supportedTargets(c)) {
      if (lower(hwy::TargetName(t)) == n) found = t;
      known += lower(hwy::TargetName(t)) + ", ";
    }
    if (!found) {
      throw std::invalid_argument("SIMD target '" + name + "': not in this build or not supported by this CPU (" +
                                  known + "scalar; avx512 for avx3, or best)");
    }
    c.scalar = false;
    c.target = found;
  }
  hwy::SetSupportedTargetsForTest(c.target);
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
}

TargetChoice& choice() {
  static TargetChoice c;
  static std::once_flag fromEnvironment;
  std::call_once(fromEnvironment, [] {
    std::lock_guard lock(c.mutex);
    hwy::GetChosenTarget().Update(hwy::SupportedTargets());
    // A target this CPU lacks is a warning, not an error: a test or benchmark run that asks for
    // one then runs on the best target there is.
    if (const char* env = std::getenv("TILECAST_SIMD"); env && *env) {
      try {
        apply(c, env);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "TILECAST_SIMD: %s; using the best target\n", e.what());
      }
    }
  });
  return c;
}

}  // namespace

RunKernels runKernels(const Volume& volume) {
  const auto& dims = volume.grid().dims;
  const std::int64_t count = dims[0] * dims[1] * dims[2];
  if (dims[0] < 2 || count < 4 || count >= (std::int64_t(1) << 30)) return {};
  TargetChoice& c = choice();
  std::lock_guard lock(c.mutex);
  if (c.scalar) return {};
  const std::size_t index = hwy::GetChosenTarget().GetIndex();
  RunKernels k;
  switch (volume.type()) {
    case VoxelType::U8:
      k = {HWY_DISPATCH_TABLE(SampleRunU8)[index], HWY_DISPATCH_TABLE(GradientRunU8)[index], nullptr,
           HWY_DISPATCH_TABLE(SampleVisibleRunU8)[index], HWY_DISPATCH_TABLE(PacketAdvanceU8)[index]};
      k.valueGradient = HWY_DISPATCH_TABLE(ValueGradientRunU8)[index];
      break;
    case VoxelType::I16:
      k = {HWY_DISPATCH_TABLE(SampleRunI16)[index], HWY_DISPATCH_TABLE(GradientRunI16)[index], nullptr,
           HWY_DISPATCH_TABLE(SampleVisibleRunI16)[index], HWY_DISPATCH_TABLE(PacketAdvanceI16)[index]};
      k.valueGradient = HWY_DISPATCH_TABLE(ValueGradientRunI16)[index];
      break;
    case VoxelType::U16:
      k = {HWY_DISPATCH_TABLE(SampleRunU16)[index], HWY_DISPATCH_TABLE(GradientRunU16)[index], nullptr,
           HWY_DISPATCH_TABLE(SampleVisibleRunU16)[index], HWY_DISPATCH_TABLE(PacketAdvanceU16)[index]};
      k.valueGradient = HWY_DISPATCH_TABLE(ValueGradientRunU16)[index];
      break;
    case VoxelType::F32:
      k = {HWY_DISPATCH_TABLE(SampleRunF32)[index], HWY_DISPATCH_TABLE(GradientRunF32)[index], nullptr,
           HWY_DISPATCH_TABLE(SampleVisibleRunF32)[index], HWY_DISPATCH_TABLE(PacketAdvanceF32)[index]};
      k.valueGradient = HWY_DISPATCH_TABLE(ValueGradientRunF32)[index];
      break;
  }
  // Gradients read a voxel beyond the cell on every side: only a volume of 4 or more a side has
  // interior points at all.
  if (dims[0] < 4 || dims[1] < 4 || dims[2] < 4) {
    k.gradient = nullptr;
    k.valueGradient = nullptr;
  }
  k.shade = HWY_DISPATCH_TABLE(ShadeRun)[index];
  k.shadeLit = HWY_DISPATCH_TABLE(ShadeLitRun)[index];
  return k;
}

}  // namespace tilecast::detail

namespace tilecast {

std::vector<std::string> simdTargets() {
  detail::TargetChoice& c = detail::choice();
  std::lock_guard lock(c.mutex);
  std::vector<std::string> out;
  for (std::int64_t t : detail::supportedTargets(c)) out.push_back(detail::lower(hwy::TargetName(t)));
  out.push_back("scalar");
  return out;
}

std::string simdTarget() {
  detail::TargetChoice& c = detail::choice();
  std::lock_guard lock(c.mutex);
  if (c.scalar) return "scalar";
  if (c.target) return detail::lower(hwy::TargetName(c.target));
  const auto all = detail::supportedTargets(c);
  return detail::lower(hwy::TargetName(all.empty() ? std::int64_t(HWY_STATIC_TARGET) : all.front()));
}

void setSimdTarget(const std::string& name) {
  detail::TargetChoice& c = detail::choice();
  std::lock_guard lock(c.mutex);
  detail::apply(c, name);
}

}  // namespace tilecast
#endif  // HWY_ONCE
