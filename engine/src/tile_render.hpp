// Rendering one tile-level: the pixels of one refinement level inside one tile.
#pragma once

#include <atomic>
#include <cstdint>

#include "raycast.hpp"
#include "tilecast/refinement.hpp"

namespace tilecast::detail {

struct TileJob {
  int x0 = 0, y0 = 0, width = 0, height = 0;  // the tile's pixels in the image
  int level = 0;
  Refinement refinement;
  float* rgba = nullptr;   // room for tileSize² pixels
  float* value = nullptr;
};

struct TileResult {
  int pixels = 0;
  std::uint64_t samples = 0, rays = 0;
  bool cancelled = false;
};

// Type-erased entry point, chosen once per frame for the voxel type, layout, mode and shading.
using TileLevelFn = TileResult (*)(const FrameSetup&, const void* sampler, const TileJob&,
                                   const std::atomic<bool>* cancel);

// Walks the level's new pixels in row-major order over its lattice: on rows that a coarser level
// already visited only the odd lattice columns are new, on the other rows every lattice column is.
template <class S, BlendMode M, bool Shade>
TileResult renderTileLevel(const FrameSetup& f, const void* samplerPtr, const TileJob& job,
                           const std::atomic<bool>* cancel) {
  const S& sampler = *static_cast<const S*>(samplerPtr);
  const int s = job.refinement.stride(job.level);
  const float bgR = float(f.background.x), bgG = float(f.background.y), bgB = float(f.background.z);
  TileResult r;
  for (int ty = 0; ty < job.height; ty += s) {
    // Checked per row so a cancel stops even the largest tile within a fraction of a millisecond.
    if (cancel && cancel->load(std::memory_order_relaxed)) {
      r.cancelled = true;
      return r;
    }
    const bool coarseRow = job.level > 0 && ty % (2 * s) == 0;
    const int xFirst = coarseRow ? s : 0, xStep = coarseRow ? 2 * s : s;
    for (int tx = xFirst; tx < job.width; tx += xStep) {
      PixelResult p = tracePixel<S, M, Shade>(f, sampler, pixelRay(f, job.x0 + tx, job.y0 + ty));
      float tr = 1.f - p.a;
      float* out = job.rgba + 4 * r.pixels;
      out[0] = p.r + tr * bgR;
      out[1] = p.g + tr * bgG;
      out[2] = p.b + tr * bgB;
      out[3] = p.a;
      job.value[r.pixels] = p.value;
      ++r.pixels;
      r.rays += p.hit;
      r.samples += p.samples;
    }
  }
  return r;
}

template <class S> TileLevelFn pickTileLevelFn(BlendMode mode, bool shade) {
  switch (mode) {
    case BlendMode::Composite:
      return shade ? &renderTileLevel<S, BlendMode::Composite, true> : &renderTileLevel<S, BlendMode::Composite, false>;
    case BlendMode::Mip: return &renderTileLevel<S, BlendMode::Mip, false>;
    case BlendMode::MinIp: return &renderTileLevel<S, BlendMode::MinIp, false>;
    case BlendMode::Average: return &renderTileLevel<S, BlendMode::Average, false>;
    case BlendMode::Xray: return &renderTileLevel<S, BlendMode::Xray, false>;
    case BlendMode::Iso:
      return shade ? &renderTileLevel<S, BlendMode::Iso, true> : &renderTileLevel<S, BlendMode::Iso, false>;
  }
  return nullptr;
}

}  // namespace tilecast::detail
