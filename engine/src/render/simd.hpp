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
// a point that is not interior (CellLocator::interior) gets an unspecified value instead.
using GradientRunFn = void (*)(const LinearVolumeView& v, const float* xs, const float* ys, const float* zs,
                               std::int32_t n, float* gx, float* gy, float* gz);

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

// The kernels for this voxel type and volume on the chosen instruction set; nullptr where the
// scalar sampler is to be used: the "scalar" target, or a volume the kernel does not take (an x
// axis of one voxel, fewer than 4 voxels, or 2^30 voxels or more; for gradients, an axis of fewer
// than 4).
struct RunKernels {
  SampleRunFn sample = nullptr;
  GradientRunFn gradient = nullptr;
  ShadeRunFn shade = nullptr;
  SampleVisibleRunFn sampleVisible = nullptr;
};
RunKernels runKernels(const Volume& volume);

}  // namespace tilecast::detail
