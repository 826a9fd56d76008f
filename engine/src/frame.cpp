#include "frame.hpp"

#include <algorithm>

#include "blocked_voxels.hpp"
#include "empty_tiles.hpp"
#include "volume_cache.hpp"
#include "voxel_dispatch.hpp"
#include "schedulers.hpp"
#include "tile_render.hpp"

namespace tilecast::detail {

namespace {
// Set while a thread is inside a sink's deliver(), so that a sink may cancel its own frame
// without deadlocking on the delivery lock it already holds.
thread_local const FrameState* tDelivering = nullptr;
}  // namespace

FrameState::FrameState(FrameRequest req, std::shared_ptr<TileSink> s)
    : request(std::move(req)), sink(std::move(s)),
      context(tbb::task_group_context::bound, tbb::task_group_context::default_traits) {
  totalPixels = std::int64_t(request.size.width) * request.size.height;
}

void FrameState::cancel() {
  if (tDelivering == this) {
    cancelled.store(true);
  } else {
    std::unique_lock lock(deliveryMutex);
    cancelled.store(true);
  }
  context.cancel_group_execution();
}

void FrameState::finish(FrameStats final) {
  {
    std::lock_guard lock(doneMutex);
    stats = std::move(final);
    finished = true;
  }
  doneCv.notify_all();
}

void validateRequest(const FrameRequest& r) {
  validateSettings(r.settings, r.size);
  r.refinement.validate();
  if (r.layout == VoxelLayout::Blocked && (r.blockSize < 2 || r.blockSize > 32))
    throw std::invalid_argument("block size must be in 2..32, got " + std::to_string(r.blockSize));
  if (r.settings.mode == BlendMode::Composite &&
      (r.transferFunction.colourPoints().empty() || r.transferFunction.opacityPoints().empty()))
    throw std::invalid_argument("render: composite mode needs a transfer function");
}

namespace {

// The sampler for this frame's voxel type and layout, and the matching tile-level function.
struct FrameSampler {
  std::shared_ptr<const void> holder;  // keeps the sampler (and blocked voxels) alive
  const void* sampler = nullptr;
  TileLevelFn fn = nullptr;
};

template <class T> FrameSampler makeSampler(const FrameRequest& r, const Volume& volume, VolumeCache& cache) {
  FrameSampler fs;
  if (r.layout == VoxelLayout::Blocked) {
    auto voxels = std::static_pointer_cast<const BlockedVoxels<T>>(cache.blocked(volume, r.blockSize));
    struct Holder {
      std::shared_ptr<const BlockedVoxels<T>> voxels;
      BlockedSampler<T> sampler;
    };
    auto h = std::make_shared<Holder>(Holder{voxels, BlockedSampler<T>(*voxels, volume.grid())});
    fs.sampler = &h->sampler;
    fs.holder = h;
    fs.fn = pickTileLevelFn<BlockedSampler<T>>(r.settings.mode, r.settings.shade);
  } else {
    auto h = std::make_shared<Sampler<T>>(volume);
    fs.sampler = h.get();
    fs.holder = h;
    fs.fn = pickTileLevelFn<Sampler<T>>(r.settings.mode, r.settings.shade);
  }
  return fs;
}

FrameSampler makeFrameSampler(const FrameRequest& r, const Volume& volume, VolumeCache& cache) {
  return withVoxelType(volume.type(), [&](auto t) { return makeSampler<decltype(t)>(r, volume, cache); });
}

}  // namespace

FrameStats runFrame(FrameState& frame, const Volume& volume, tbb::task_arena& arena) {
  const FrameRequest& r = frame.request;
  FrameStats stats;
  stats.epoch = r.epoch;
  stats.threads = arena.max_concurrency();
  if (frame.cancelled.load()) {
    stats.cancelled = true;
    return stats;
  }
  const double setupStart = frame.msSinceStart();
  FrameSetup setup = makeFrameSetup(volume, r.transferFunction, r.camera, r.settings, r.size);
  attachSkipping(setup, volume, r.settings);
  const FrameSampler fs = makeFrameSampler(r, volume, volume.cache());
  const Refinement ref = r.refinement;
  const int ts = ref.tileSize;
  const int tilesX = (r.size.width + ts - 1) / ts, tilesY = (r.size.height + ts - 1) / ts;
  const int tiles = tilesX * tilesY;
  const int levels = ref.levels;

  // An empty tile is rendered as its top-left pixel alone and delivered as a fill; its finer
  // levels are never scheduled.
  const std::vector<std::uint8_t> emptyTile =
      r.emptyTiles ? findEmptyTiles(setup, ts) : std::vector<std::uint8_t>(std::size_t(tiles), 0);
  std::vector<int> tileLevels(emptyTile.size());
  for (std::size_t t = 0; t < tileLevels.size(); ++t) tileLevels[t] = emptyTile[t] ? 1 : levels;
  stats.setupMs = frame.msSinceStart() - setupStart;

  // One scratch buffer per arena slot: a worker renders one tile-level at a time.
  const int slots = arena.max_concurrency() + 1;
  std::vector<std::vector<float>> rgbaScratch(std::size_t(slots), std::vector<float>(std::size_t(ts) * ts * 4));
  std::vector<std::vector<float>> valueScratch(std::size_t(slots), std::vector<float>(std::size_t(ts) * ts));
  std::vector<TaskRecord> records(std::size_t(tiles) * levels);
  std::vector<char> delivered(std::size_t(tiles) * levels, 0);
  std::atomic<std::uint64_t> rays{0}, samples{0};

  TileLevelTask task = [&](int tile, int level) -> bool {
    if (frame.cancelled.load(std::memory_order_relaxed)) return false;
    int slot = std::clamp(tbb::this_task_arena::current_thread_index(), 0, slots - 1);
    TileLevel out;
    out.epoch = r.epoch;
    out.tileX = tile % tilesX;
    out.tileY = tile / tilesX;
    out.x0 = out.tileX * ts;
    out.y0 = out.tileY * ts;
    out.width = std::min(ts, r.size.width - out.x0);
    out.height = std::min(ts, r.size.height - out.y0);
    out.level = level;
    out.refinement = ref;
    out.fill = emptyTile[std::size_t(tile)] != 0;
    TileJob job;
    job.x0 = out.x0;
    job.y0 = out.y0;
    // A fill's pixel is traced like any other pixel, so it is exactly what each of the tile's
    // pixels would have been.
    job.width = out.fill ? 1 : out.width;
    job.height = out.fill ? 1 : out.height;
    job.level = level;
    job.refinement = ref;
    job.rgba = rgbaScratch[std::size_t(slot)].data();
    job.value = valueScratch[std::size_t(slot)].data();
    double t0 = frame.msSinceStart();
    TileResult res = fs.fn(setup, fs.sampler, job, &frame.cancelled);
    if (res.cancelled) return false;
    rays.fetch_add(res.rays, std::memory_order_relaxed);
    samples.fetch_add(res.samples, std::memory_order_relaxed);

    out.rgba = {job.rgba, std::size_t(res.pixels) * 4};
    out.value = {job.value, std::size_t(res.pixels)};
    out.pixelCount = res.pixels;
    out.startMs = t0;
    out.thread = slot;
    out.samples = res.samples;
    const int completed = out.fill ? out.width * out.height : res.pixels;  // pixels of the image
    {
      std::shared_lock lock(frame.deliveryMutex);
      if (frame.cancelled.load(std::memory_order_relaxed)) return false;
      out.endMs = frame.msSinceStart();
      TaskRecord& rec = records[std::size_t(tile) * levels + level];
      rec = {out.tileX, out.tileY, level, slot, t0, out.endMs, res.samples, completed,
             frame.sequence.fetch_add(1, std::memory_order_relaxed), out.fill};
      delivered[std::size_t(tile) * levels + level] = 1;
      tDelivering = &frame;
      frame.sink->deliver(out);
      tDelivering = nullptr;
    }
    frame.pixelsDelivered.fetch_add(completed, std::memory_order_relaxed);
    return true;
  };

  arena.execute([&] {
    switch (r.scheduler) {
      case Scheduler::Levels: runLevels(tileLevels, levels, task, frame.context); break;
      case Scheduler::FlowGraph: runFlowGraph(tileLevels, levels, arena.max_concurrency(), task, frame.context); break;
      case Scheduler::Queues: runQueues(tileLevels, arena.max_concurrency(), task, frame.cancelled); break;
    }
  });

  stats.cancelled = frame.cancelled.load();
  stats.rays = rays.load();
  stats.samples = samples.load();
  stats.pixels = frame.pixelsDelivered.load();
  double level0 = 0;
  bool allLevel0 = true;
  for (int t = 0; t < tiles; ++t) {
    const std::size_t i = std::size_t(t) * levels;
    if (!delivered[i]) allLevel0 = false;
    else level0 = std::max(level0, records[i].endMs);
  }
  stats.level0Ms = allLevel0 ? level0 : 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!delivered[i]) continue;
    ++stats.tileLevels;
    stats.emptyTiles += records[i].fill;
    stats.totalMs = std::max(stats.totalMs, records[i].endMs);
    if (r.recordTrace) stats.trace.push_back(records[i]);
  }
  std::sort(stats.trace.begin(), stats.trace.end(),
            [](const TaskRecord& a, const TaskRecord& b) { return a.sequence < b.sequence; });
  return stats;
}

}  // namespace tilecast::detail

void tilecast::validateRequest(const FrameRequest& request) { detail::validateRequest(request); }
