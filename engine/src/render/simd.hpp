// Runs of trilinear samples along a ray, several at once with SIMD (Google Highway, chosen at run
// time for the CPU), bit for bit the values Sampler<T>::sample gives one at a time.
#pragma once

#include <cstddef>
#include <cstdint>

#include "setup/voxel_cells.hpp"
#include "tilecast/volume.hpp"

namespace tilecast::detail {

// A run is at most this many samples; its output buffer holds kSampleRunCapacity floats (the
// kernel writes whole vectors, up to 16 lanes past the run).
inline constexpr int kSampleRunMax = 32;
inline constexpr int kSampleRunCapacity = kSampleRunMax + 16;

// A linear volume as the kernel reads it: strides in voxels, clamping as CellLocator does.
struct LinearVolumeView {
  const std::byte* data = nullptr;
  std::int32_t sy = 0, sz = 0;  // voxels per row and per slice
  std::int32_t dy = 0, dz = 0;  // the offsets of the next voxel in y and z (0 on an axis of one voxel)
  float max[3] = {0, 0, 0};     // dims − 1
  std::int32_t last[3] = {0, 0, 0};  // the last cell's index, max(dims − 2, 0)
};

// out[i] = the sample at o + t·d, t = t0 + (float(k0 + i) + 0.5)·step, for i < n ≤ kSampleRunMax:
// exactly the scalar expression, operation by operation (no fused multiply-add).
using SampleRunFn = void (*)(const LinearVolumeView& v, const float* o, const float* d, float t0, float step,
                             std::int32_t k0, std::int32_t n, float* out);

// Some of the samples i < n ≤ kSampleRunMax of such a run, in order, among them every sample whose
// cell `cells` marks visible: idx[q] = i and out[q] = the sample, for q below the count returned
// (idx and out hold kSampleRunCapacity values). The samples left out have opacity 0 under the
// table the cells were classified with. The kernels leave out whole vectors of samples.
using SampleVisibleRunFn = std::int32_t (*)(const LinearVolumeView& v, const VoxelCellView& cells, const float* o,
                                            const float* d, float t0, float step, std::int32_t k0, std::int32_t n,
                                            std::int32_t* idx, float* out);

// g{x,y,z}[i] = cellGradient at the point (xs[i], ys[i], zs[i]) for i < n ≤ kSampleRunMax, exactly;
// a point that is not interior (CellLocator::interior) gets an unspecified value instead. Returns
// those points: bit i set where point i is not interior.
using GradientRunFn = std::uint32_t (*)(const LinearVolumeView& v, const float* xs, const float* ys, const float* zs,
                                        std::int32_t n, float* gx, float* gy, float* gz);

// out[i] as SampleRunFn gives it and (gx, gy, gz)[i] as GradientRunFn gives it at that sample's
// point, for i < n ≤ kSampleRunMax, from one read of the voxels; a sample whose point is not
// interior gets unspecified values instead, and its bit set in the result.
using ValueGradientRunFn = std::uint32_t (*)(const LinearVolumeView& v, const float* o, const float* d, float t0,
                                             float step, std::int32_t k0, std::int32_t n, float* out, float* gx,
                                             float* gy, float* gz);

// Blinn–Phong with a headlight (shadeColour), for a whole-number shininess `power`.
struct ShadeParams {
  float m[3][3];    // world gradient from index-space gradient
  float light[3];   // towards the eye
  float ka, kd, ks;
  int power;
};
// r, g, b (n ≤ kSampleRunMax, kSampleRunCapacity floats each) shaded in place by the gradients,
// exactly as shadeColour does one at a time.
using ShadeRunFn = void (*)(const ShadeParams& p, const float* gx, const float* gy, const float* gz, std::int32_t n,
                            float* r, float* g, float* b);
// The same with each sample's own light (lx, ly, lz)[i] instead of p.light: samples of several
// rays of a perspective view.
using ShadeLitRunFn = void (*)(const ShadeParams& p, const float* lx, const float* ly, const float* lz,
                               const float* gx, const float* gy, const float* gz, std::int32_t n, float* r, float* g,
                               float* b);

// Packets of rays, one ray per lane, marched together: what a lane of PacketAdvanceFn reads of
// the frame. The macrocells' codes and the voxel cells are optional (nullptr: none).
inline constexpr int kPacketMax = 16;
// What a call of PacketAdvanceFn logs at most: turns in which some lane had a visible sample.
inline constexpr int kPacketLogTurns = 16;
struct PacketView {
  LinearVolumeView volume;
  // Per macrocell (EmptyCells::leapCodes): its leap reach (1 … 127), plus 128 where it is empty;
  // readable 3 bytes past the last cell.
  const std::uint8_t* leap = nullptr;
  std::int32_t cellSize = 1, cells[3] = {0, 0, 0};
  float cellInvSize = 1;
  VoxelCellView voxelCells;  // words nullptr: none
  // TfTable's entries from the transparent one kept for NaN on: r, g, b, alpha each.
  const float* tfEntries = nullptr;
  float tfLo = 0, tfScale = 0, tfLast = 0;  // TfTable::lo(), scale() and kEntries − 1
  float step = 1, invStep = 1;  // Segments::step and invStep, the same for every ray of a frame
  // A lane stops once its transmission, as the kernel estimates it in float, is below this:
  // 0.9 of the frame's early termination, so that it stops only where the exact transmission
  // has ended the ray (the estimate's relative error over kMaxSamplesPerPixel samples is under
  // 4 %); 0 or less: never.
  float stopBelow = 0;
};

// The lanes of a packet. Lane j's ray is o + t·d (voxel coordinates); its samples are Segments'
// (t0 + (k + 0.5)·step for k < count − 1, lastT for the last); k is its next sample to look at,
// and a lane with k ≥ count is done (set k = count to end one). invD is 1/d, 0 where d is 0.
struct alignas(64) PacketLanes {
  float ox[kPacketMax], oy[kPacketMax], oz[kPacketMax];
  float dx[kPacketMax], dy[kPacketMax], dz[kPacketMax];
  float invDx[kPacketMax], invDy[kPacketMax], invDz[kPacketMax];
  float t0[kPacketMax], lastT[kPacketMax];
  std::int32_t k[kPacketMax], count[kPacketMax];
  // The kernel's own: where the lane's current cube of cells that are not empty ends (a sample
  // index; start at 0), its transmission estimate (start at 1), and the samples it has looked at
  // in such cells.
  std::int32_t runEnd[kPacketMax];
  float transmission[kPacketMax];
  std::int32_t taken[kPacketMax];
  // The log: in turn t of the call, lane j's sample logK[t][j] (with value logValue[t][j], and
  // logTaken[t][j] samples looked at so far) is visible where bit j of logVisible[t] is set.
  std::uint32_t logVisible[kPacketLogTurns];
  std::int32_t logK[kPacketLogTurns][kPacketMax];
  std::int32_t logTaken[kPacketLogTurns][kPacketMax];
  float logValue[kPacketLogTurns][kPacketMax];
};

// Marches every lane that is not done: it leaps over the empty macrocells' cubes
// (EmptyCells::reach), passes over the samples whose voxel cell is not visible, and logs those
// that the table makes visible (opacity > 0 before any rescaling of the last sample's), each
// with its value bit for bit Sampler<T>::sample. It stops once kPacketLogTurns turns are logged
// or every lane is done, and returns the turns logged. A lane may go on past the sample where
// its exact transmission ends it, but stops soon after (stopBelow).
using PacketAdvanceFn = std::int32_t (*)(const PacketView& v, PacketLanes& lanes);

// The kernels for this voxel type and volume on the chosen instruction set; nullptr where the
// scalar sampler is to be used: the "scalar" target, or a volume the kernel does not take (an x
// axis of one voxel, fewer than 4 voxels, or 2^30 voxels or more; for gradients, an axis of fewer
// than 4).
struct RunKernels {
  SampleRunFn sample = nullptr;
  GradientRunFn gradient = nullptr;
  ShadeRunFn shade = nullptr;
  SampleVisibleRunFn sampleVisible = nullptr;
  PacketAdvanceFn packet = nullptr;
  ShadeLitRunFn shadeLit = nullptr;
  ValueGradientRunFn valueGradient = nullptr;  // null where gradient is
};
RunKernels runKernels(const Volume& volume);

}  // namespace tilecast::detail
