#include "schedule/frame_runner.hpp"

#include <algorithm>
#include <numeric>
#include <optional>
#include <vector>

#include "core/check.hpp"
#include "render/tile_render.hpp"
#include "schedule/schedulers.hpp"
#include "setup/empty_tiles.hpp"
#include "setup/frame_setup.hpp"
#include "tilecast/quality.hpp"

namespace tilecast::detail {

namespace {

// What every task of a frame reads, fixed before the first one starts.
struct FramePlan {
  SamplingChoice sampling;
  FrameSetup setup;
  TileGrid tiles;
  std::vector<std::uint8_t> emptyTile;  // per tile: rendered as one pixel and delivered as a fill
  std::vector<int> tileLevels;          // per tile: the levels scheduled (1 for an empty tile)
};

// The sampling (chosen for the quality target where the settings leave it open), the set-up and
// the empty tiles. Runs in the frame's arena: the quality control's probes are parallel.
void planFrame(FramePlan& plan, const FrameRequest& r) {
  plan.sampling = chooseSampling(r.scene, r.settings, r.camera, r.size);
  RenderSettings s = r.settings;
  s.stepMm = plan.sampling.stepMm;
  s.ertAlpha = plan.sampling.ertAlpha;
  plan.setup = makeFrameSetup(r.scene, r.camera, s, r.size);
  plan.tiles = TileGrid(r.size.width, r.size.height, r.refinement.tileSize);
  plan.emptyTile = r.emptyTiles ? findEmptyTiles(plan.setup, plan.tiles)
                                : std::vector<std::uint8_t>(std::size_t(plan.tiles.count()), 0);
  TILECAST_CHECK_EQ(plan.emptyTile.size(), std::size_t(plan.tiles.count()));
  plan.tileLevels.resize(plan.emptyTile.size());
  for (std::size_t t = 0; t < plan.tileLevels.size(); ++t) plan.tileLevels[t] = plan.emptyTile[t] ? 1 : r.refinement.levels;
}

// The work of one tile-level, run by the scheduler on any arena thread, and what the frame's
// tasks leave behind for its statistics.
class TileLevelTasks {
 public:
  TileLevelTasks(FrameState& frame, const FramePlan& plan, const TileRenderer& renderTile, int slots)
      : m_frame(frame), m_plan(plan), m_renderTile(renderTile), m_slots(slots),
        m_rgba(std::size_t(slots), std::vector<float>(std::size_t(plan.tiles.tileSize()) * plan.tiles.tileSize() * 4)),
        m_value(std::size_t(slots), std::vector<float>(std::size_t(plan.tiles.tileSize()) * plan.tiles.tileSize())),
        m_records(std::size_t(plan.tiles.count()) * frame.request.refinement.levels),
        m_delivered(m_records.size(), 0) {}

  // Renders and delivers level `level` of tile `tile`; returns its samples, or nothing if the
  // frame was cancelled.
  std::optional<std::uint64_t> run(int tile, int level);
  FrameStats collect(FrameStats stats) const;

 private:
  FrameState& m_frame;
  const FramePlan& m_plan;
  const TileRenderer& m_renderTile;
  const int m_slots;
  // One scratch buffer per arena slot: a worker renders one tile-level at a time.
  std::vector<std::vector<float>> m_rgba, m_value;
  std::vector<TaskRecord> m_records;  // per tile-level, [tile · levels + level]
  std::vector<char> m_delivered;
  std::atomic<std::uint64_t> m_rays{0}, m_samples{0};
};

std::optional<std::uint64_t> TileLevelTasks::run(int tile, int level) {
  if (m_frame.cancelled.load(std::memory_order_relaxed)) return std::nullopt;
  const FrameRequest& r = m_frame.request;
  const int slot = std::clamp(tbb::this_task_arena::current_thread_index(), 0, m_slots - 1);
  const TileRect rect = m_plan.tiles.tile(tile);
  TileLevel out;
  out.epoch = r.epoch;
  out.tileX = rect.tileX, out.tileY = rect.tileY;
  out.x0 = rect.x0, out.y0 = rect.y0;
  out.width = rect.width, out.height = rect.height;
  out.level = level;
  out.refinement = r.refinement;
  out.fill = m_plan.emptyTile[std::size_t(tile)] != 0;
  TILECAST_DCHECK(!out.fill || level == 0);
  TileJob job;
  job.x0 = out.x0, job.y0 = out.y0;
  // A fill's pixel is traced like any other pixel, so it is exactly what each of the tile's
  // pixels would have been.
  job.width = out.fill ? 1 : out.width;
  job.height = out.fill ? 1 : out.height;
  job.level = level;
  job.refinement = r.refinement;
  job.rgba = m_rgba[std::size_t(slot)].data();
  job.value = m_value[std::size_t(slot)].data();
  const double t0 = m_frame.msSinceStart();
  const TileResult res = m_renderTile(job, &m_frame.cancelled);
  if (res.cancelled) return std::nullopt;
  TILECAST_CHECK_EQ(res.pixels, r.refinement.newPixels(job.width, job.height, level));
  m_rays.fetch_add(res.rays, std::memory_order_relaxed);
  m_samples.fetch_add(res.samples, std::memory_order_relaxed);

  out.rgba = {job.rgba, std::size_t(res.pixels) * 4};
  out.value = {job.value, std::size_t(res.pixels)};
  out.pixelCount = res.pixels;
  out.startMs = t0;
  out.thread = slot;
  out.samples = res.samples;
  const int completed = out.fill ? out.width * out.height : res.pixels;  // pixels of the image
  const std::size_t index = std::size_t(tile) * r.refinement.levels + level;
  const bool delivered = m_frame.deliver(out, [&](const TileLevel& d) {
    m_records[index] = {d.tileX, d.tileY, level, slot, t0, d.endMs, res.samples, completed,
                        m_frame.sequence.fetch_add(1, std::memory_order_relaxed), d.fill};
    m_delivered[index] = 1;
  });
  if (!delivered) return std::nullopt;
  m_frame.pixelsDelivered.fetch_add(completed, std::memory_order_relaxed);
  return res.samples;
}

FrameStats TileLevelTasks::collect(FrameStats stats) const {
  const int levels = m_frame.request.refinement.levels;
  stats.cancelled = m_frame.cancelled.load();
  stats.rays = m_rays.load();
  stats.samples = m_samples.load();
  stats.pixels = m_frame.pixelsDelivered.load();
  double level0 = 0;
  bool allLevel0 = true;
  for (int t = 0; t < m_plan.tiles.count(); ++t) {
    const std::size_t i = std::size_t(t) * levels;
    if (!m_delivered[i]) allLevel0 = false;
    else level0 = std::max(level0, m_records[i].endMs);
  }
  stats.level0Ms = allLevel0 ? level0 : 0;
  for (std::size_t i = 0; i < m_records.size(); ++i) {
    if (!m_delivered[i]) continue;
    ++stats.tileLevels;
    stats.emptyTiles += m_records[i].fill;
    stats.totalMs = std::max(stats.totalMs, m_records[i].endMs);
    if (m_frame.request.recordTrace) stats.trace.push_back(m_records[i]);
  }
  std::sort(stats.trace.begin(), stats.trace.end(),
            [](const TaskRecord& a, const TaskRecord& b) { return a.sequence < b.sequence; });
  TILECAST_CHECK_LE(stats.pixels, m_frame.totalPixels);
  if (!stats.cancelled) {
    TILECAST_CHECK_EQ(stats.pixels, m_frame.totalPixels);
    TILECAST_CHECK_EQ(stats.tileLevels, std::accumulate(m_plan.tileLevels.begin(), m_plan.tileLevels.end(), 0));
  }
  return stats;
}

}  // namespace

FrameStats runFrame(FrameState& frame, tbb::task_arena& arena) {
  const FrameRequest& r = frame.request;
  FrameStats stats;
  stats.epoch = r.epoch;
  stats.threads = arena.max_concurrency();
  if (frame.cancelled.load()) {
    stats.cancelled = true;
    return stats;
  }
  const double setupStart = frame.msSinceStart();
  FramePlan plan;
  arena.execute([&] { planFrame(plan, r); });
  stats.stepMm = plan.sampling.stepMm;
  stats.ertAlpha = plan.sampling.ertAlpha;
  stats.predictedPsnrDb = plan.sampling.predictedPsnrDb;
  const TileRenderer renderTile = makeTileRenderer(plan.setup, *r.scene.primary().volume, r.layout == VoxelLayout::Blocked ? r.blockSize : 0);
  stats.setupMs = frame.msSinceStart() - setupStart;

  TileLevelTasks tasks(frame, plan, renderTile, arena.max_concurrency() + 1);
  const TileLevelTask task = [&tasks](int tile, int level) { return tasks.run(tile, level); };
  arena.execute([&] {
    switch (r.scheduler) {
      case Scheduler::Levels: runLevels(plan.tileLevels, r.refinement.levels, task, frame.context); break;
      case Scheduler::FlowGraph:
        runFlowGraph(plan.tileLevels, r.refinement.levels, arena.max_concurrency(), task, frame.context);
        break;
      case Scheduler::Queues: runQueues(plan.tileLevels, arena.max_concurrency(), task, frame.cancelled); break;
    }
  });
  return tasks.collect(stats);
}

}  // namespace tilecast::detail
