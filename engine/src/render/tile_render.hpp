// Rendering one tile-level: the pixels of one refinement level inside one tile, with the frame's
// sampler and integrator fixed at compile time.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "volume/voxel_dispatch.hpp"
#include "render/integrators.hpp"
#include "render/packet.hpp"
#include "render/sampler.hpp"
#include "tilecast/refinement.hpp"
#include "volume/volume_cache.hpp"

namespace tilecast::detail {

struct TileJob {
  int x0 = 0, y0 = 0, width = 0, height = 0;  // the tile's pixels in the image
  int level = 0;
  Refinement refinement;
  float* rgba = nullptr;  // room for tileSize² pixels
  float* value = nullptr;
};

struct TileResult {
  int pixels = 0;
  std::uint64_t samples = 0, rays = 0;
  bool cancelled = false;
};

// The level's new pixels in the order forEachNewRow gives them, composited over the background.
// The cancel flag is read once per row, so a cancel stops even the largest tile within a fraction
// of a millisecond.
template <class I, class S>
TileResult renderTileLevel(const FrameSetup& f, const S& sampler, const TileJob& job, const std::atomic<bool>* cancel) {
  const float bgR = float(f.background.x), bgG = float(f.background.y), bgB = float(f.background.z);
  TileResult r;
  r.cancelled = !forEachNewRow(job.refinement, job.height, job.level, [&](int ty, int xFirst, int xStep) {
    if (cancel && cancel->load(std::memory_order_relaxed)) return false;
    for (int tx = xFirst; tx < job.width; tx += xStep) {
      const PixelResult p = tracePixel<I>(f, sampler, pixelRay(f, job.x0 + tx, job.y0 + ty));
      const float tr = 1.f - p.a;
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
    return true;
  });
  return r;
}

// The same, a packet of rays at a time (render/packet.hpp): the level's pixels in the same order,
// each the same bit for bit. A packet takes pixels that lie close together (blocks of 4 columns
// of 4 rows), whose rays stay close.
template <bool Shade, class T>
TileResult renderTileLevelPackets(const FrameSetup& f, const Sampler<T>& sampler, const PacketView& view,
                                  const TileJob& job, const std::atomic<bool>* cancel) {
  const float bgR = float(f.background.x), bgG = float(f.background.y), bgB = float(f.background.z);
  constexpr int kRows = 4, kColumns = 4;
  struct Pixel {
    int x, y, slot;
  };
  thread_local std::vector<Pixel> group, byBlock;
  thread_local std::vector<int> blockStart;
  group.clear();
  TileResult r;
  int rows = 0;
  const int blocks = (job.width + kColumns - 1) / kColumns;
  auto trace = [&] {
    // The rows' pixels by block of columns, each block's in the order they came (a counting sort).
    blockStart.assign(std::size_t(blocks) + 1, 0);
    for (const Pixel& p : group) ++blockStart[std::size_t(p.x / kColumns) + 1];
    for (int b = 0; b < blocks; ++b) blockStart[std::size_t(b) + 1] += blockStart[std::size_t(b)];
    byBlock.resize(group.size());
    for (const Pixel& p : group) byBlock[std::size_t(blockStart[std::size_t(p.x / kColumns)]++)] = p;
    group.swap(byBlock);
    Ray rays[kPacketMax];
    PixelResult results[kPacketMax];
    for (std::size_t first = 0; first < group.size(); first += kPacketMax) {
      const int n = int(std::min<std::size_t>(kPacketMax, group.size() - first));
      for (int q = 0; q < n; ++q) rays[q] = pixelRay(f, job.x0 + group[first + q].x, job.y0 + group[first + q].y);
      // A packet's turns cost the same however few of its lanes are used: a few rays (the coarse
      // levels' sparse pixels, a group's remainder) go one at a time.
      if (n >= kPacketMax / 2) tracePacket<Shade>(f, sampler, view, rays, n, results);
      else
        for (int q = 0; q < n; ++q) results[q] = tracePixel<CompositeIntegrator<Shade>>(f, sampler, rays[q]);
      for (int q = 0; q < n; ++q) {
        const PixelResult& p = results[q];
        const int slot = group[first + q].slot;
        const float tr = 1.f - p.a;
        float* out = job.rgba + 4 * slot;
        out[0] = p.r + tr * bgR;
        out[1] = p.g + tr * bgG;
        out[2] = p.b + tr * bgB;
        out[3] = p.a;
        job.value[slot] = p.value;
        r.rays += p.hit;
        r.samples += p.samples;
      }
    }
    r.pixels += int(group.size());
    group.clear();
    rows = 0;
  };
  r.cancelled = !forEachNewRow(job.refinement, job.height, job.level, [&](int ty, int xFirst, int xStep) {
    if (cancel && cancel->load(std::memory_order_relaxed)) return false;
    for (int tx = xFirst; tx < job.width; tx += xStep) group.push_back({tx, ty, r.pixels + int(group.size())});
    if (++rows == kRows) trace();
    return true;
  });
  if (!r.cancelled && !group.empty()) trace();
  return r;
}

// fn(sampler, integrator, keepAlive) for the frame's sampler (the primary field's voxel type, in
// blocks of blockSize³ from the volume's cache or, for blockSize 0, linear) and integrator (the
// setup's mode); keepAlive owns what the sampler reads. Picked once, at compile time.
template <class F> decltype(auto) withFrameSampler(const FrameSetup& setup, const Volume& volume, int blockSize, F&& fn) {
  return withVoxelType(volume.type(), [&](auto type) {
    using T = decltype(type);
    return withIntegrator(setup, [&](auto integrator) {
      if (blockSize > 0) {
        auto voxels = VolumeCache::blocked<T>(volume, blockSize);
        return fn(BlockedSampler<T>(*voxels, volume.grid()), integrator, voxels);
      }
      return fn(Sampler<T>(volume), integrator, nullptr);
    });
  });
}

// Renders one tile-level of a frame; thread-safe, any number of calls at once.
using TileRenderer = std::function<TileResult(const TileJob&, const std::atomic<bool>* cancel)>;

// The tile renderer of a frame. `setup` must outlive it.
inline TileRenderer makeTileRenderer(const FrameSetup& setup, const Volume& volume, int blockSize) {
  return withFrameSampler(setup, volume, blockSize, [&setup](auto sampler, auto integrator, auto keepAlive) {
    using I = decltype(integrator);
    using S = decltype(sampler);
    if constexpr (kPacketCapable<I, S>) {
      if (sampler.packetKernel() && packetsPay(setup)) {
        const PacketView view = packetView(setup, sampler.kernelView());
        return TileRenderer([&setup, sampler, view](const TileJob& job, const std::atomic<bool>* cancel) {
          return renderTileLevelPackets<I::kShade>(setup, sampler, view, job, cancel);
        });
      }
    }
    return TileRenderer([&setup, sampler, keepAlive](const TileJob& job, const std::atomic<bool>* cancel) {
      return renderTileLevel<I>(setup, sampler, job, cancel);
    });
  });
}

// Traces any world-space rays with the frame's sampler and integrator; thread-safe. `setup` must
// outlive it. For probes off the image (the quality control), not for pixels.
using RayTracer = std::function<PixelResult(const Ray&)>;

inline RayTracer makeRayTracer(const FrameSetup& setup, const Volume& volume) {
  return withFrameSampler(setup, volume, 0, [&setup](auto sampler, auto integrator, auto) {
    using I = decltype(integrator);
    return RayTracer([&setup, sampler](const Ray& ray) { return tracePixel<I>(setup, sampler, ray); });
  });
}

}  // namespace tilecast::detail
