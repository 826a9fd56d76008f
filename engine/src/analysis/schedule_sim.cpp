// The scheduling simulator: workloads, results and the Levels policy. The two event-driven
// policies (Queues, FlowGraph) are in schedule_sim_events.cpp.
#include "analysis/schedule_sim_run.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <string>

namespace tilecast {

double CostModel::barrierUs(int processors) const {
  // A tree barrier takes ceil(log2 P) rounds of cache-line hand-offs; one processor needs none.
  int rounds = 0;
  while ((1 << rounds) < processors) ++rounds;
  return barrierUsPerRound * rounds;
}

SimWorkload SimWorkload::fromTrace(std::span<const TaskRecord> trace) {
  if (trace.empty()) throw std::invalid_argument("simulator: the trace holds no tile-levels");
  SimWorkload w;
  for (const TaskRecord& r : trace) {
    if (r.tileX < 0 || r.tileY < 0 || r.level < 0)
      throw std::invalid_argument("simulator: negative tile or level index in the trace");
    w.tilesX = std::max(w.tilesX, r.tileX + 1);
    w.tilesY = std::max(w.tilesY, r.tileY + 1);
    w.levels = std::max(w.levels, r.level + 1);
  }
  auto tileOf = [&](const TaskRecord& r) {
    return std::size_t(r.tileY) * std::size_t(w.tilesX) + std::size_t(r.tileX);
  };
  w.tileLevels.assign(std::size_t(w.tiles()), w.levels);
  for (const TaskRecord& r : trace)
    if (r.fill) w.tileLevels[tileOf(r)] = 1;
  for (const TaskRecord& r : trace)
    if (r.level >= w.tileLevels[tileOf(r)])
      throw std::invalid_argument("simulator: the trace holds level " + std::to_string(r.level) + " of tile (" +
                                  std::to_string(r.tileX) + "," + std::to_string(r.tileY) +
                                  "), which was delivered as a fill");
  const std::size_t n = std::size_t(w.tilesX) * std::size_t(w.tilesY) * std::size_t(w.levels);
  const std::size_t expected = std::size_t(w.tasks());
  if (expected != trace.size())
    throw std::invalid_argument("simulator: the trace holds " + std::to_string(trace.size()) + " tile-levels but a " +
                                std::to_string(w.tilesX) + "x" + std::to_string(w.tilesY) + " grid of " +
                                std::to_string(w.levels) + " levels has " + std::to_string(expected) +
                                " (was the frame cancelled?)");
  // The levels a filled tile lacks stay at cost 0 and no pixels.
  w.costMs.assign(n, 0.0);
  w.pixels.assign(n, 0);
  w.samples.assign(n, 0);
  std::vector<char> seen(n, 0);
  for (const TaskRecord& r : trace) {
    const std::size_t i = tileOf(r) * std::size_t(w.levels) + std::size_t(r.level);
    // Appended piecewise: `"L" + std::to_string(...)` trips g++ 12's -Wrestrict at -O3.
    std::string where = "L";
    where += std::to_string(r.level) + " (" + std::to_string(r.tileX) + "," + std::to_string(r.tileY) + ")";
    if (seen[i]++) throw std::invalid_argument("simulator: tile-level " + where + " appears twice in the trace");
    if (!(r.endMs >= r.startMs) || !std::isfinite(r.endMs - r.startMs))
      throw std::invalid_argument("simulator: tile-level " + where + " ends before it starts");
    w.costMs[i] = r.endMs - r.startMs;
    w.pixels[i] = r.pixels;
    w.samples[i] = r.samples;
  }
  return w;
}

SimWorkload SimWorkload::medianOf(std::span<const SimWorkload> runs) {
  if (runs.empty()) throw std::invalid_argument("simulator: no workloads to take the median of");
  SimWorkload w = runs.front();
  for (const SimWorkload& r : runs) {
    r.validate();
    if (r.tilesX != w.tilesX || r.tilesY != w.tilesY || r.levels != w.levels || r.tileLevels != w.tileLevels)
      throw std::invalid_argument("simulator: the traces are not of the same frame (grid " + std::to_string(r.tilesX) +
                                  "x" + std::to_string(r.tilesY) + ", " + std::to_string(r.levels) +
                                  " levels, or other empty tiles, against " + std::to_string(w.tilesX) + "x" +
                                  std::to_string(w.tilesY) + ", " + std::to_string(w.levels) + ")");
  }
  std::vector<double> costs(runs.size());
  for (std::size_t i = 0; i < w.costMs.size(); ++i) {
    for (std::size_t r = 0; r < runs.size(); ++r) costs[r] = runs[r].costMs[i];
    std::sort(costs.begin(), costs.end());
    const std::size_t mid = costs.size() / 2;
    w.costMs[i] = costs.size() % 2 ? costs[mid] : 0.5 * (costs[mid - 1] + costs[mid]);
  }
  return w;
}

SimWorkload SimWorkload::uniform(int tilesX, int tilesY, std::span<const double> levelCostMs,
                                 std::span<const int> levelPixels) {
  if (tilesX < 1 || tilesY < 1 || levelCostMs.empty() || levelCostMs.size() != levelPixels.size())
    throw std::invalid_argument("simulator: a uniform workload needs tiles and one cost and pixel count per level");
  SimWorkload w;
  w.tilesX = tilesX;
  w.tilesY = tilesY;
  w.levels = static_cast<int>(levelCostMs.size());
  w.tileLevels.assign(std::size_t(w.tiles()), w.levels);
  for (int t = 0; t < w.tiles(); ++t) {
    w.costMs.insert(w.costMs.end(), levelCostMs.begin(), levelCostMs.end());
    w.pixels.insert(w.pixels.end(), levelPixels.begin(), levelPixels.end());
  }
  w.validate();
  return w;
}

int SimWorkload::tasks() const { return std::accumulate(tileLevels.begin(), tileLevels.end(), 0); }

double SimWorkload::totalCostMs() const { return std::accumulate(costMs.begin(), costMs.end(), 0.0); }

double SimWorkload::criticalPathMs() const {
  double longest = 0;
  for (int t = 0; t < tiles(); ++t) {
    auto first = costMs.begin() + std::ptrdiff_t(t) * levels;
    longest = std::max(longest, std::accumulate(first, first + levels, 0.0));
  }
  return longest;
}

std::int64_t SimWorkload::totalPixels() const {
  return std::accumulate(pixels.begin(), pixels.end(), std::int64_t(0));
}

void SimWorkload::validate() const {
  if (tilesX < 1 || tilesY < 1 || levels < 1)
    throw std::invalid_argument("simulator: the workload needs at least one tile and one level");
  const std::size_t n = std::size_t(tiles()) * std::size_t(levels);
  if (costMs.size() != n || pixels.size() != n || (!samples.empty() && samples.size() != n))
    throw std::invalid_argument("simulator: the workload needs " + std::to_string(n) +
                                " costs and pixel counts (and sample counts, if any)");
  if (tileLevels.size() != std::size_t(tiles()))
    throw std::invalid_argument("simulator: the workload needs a level count per tile");
  for (int l : tileLevels)
    if (l < 1 || l > levels) throw std::invalid_argument("simulator: a tile's level count is outside 1..levels");
  for (double c : costMs)
    if (!(c >= 0) || !std::isfinite(c)) throw std::invalid_argument("simulator: a tile-level cost is negative or not finite");
  for (int p : pixels)
    if (p < 0) throw std::invalid_argument("simulator: a tile-level pixel count is negative");
}

double SimResult::timeToFractionMs(double fraction) const {
  if (doneMs.empty() || cumulativePixels.back() <= 0 || fraction <= 0) return 0;
  const double target = std::min(fraction, 1.0) * double(cumulativePixels.back());
  auto it = std::partition_point(cumulativePixels.begin(), cumulativePixels.end(),
                                 [&](std::int64_t done) { return double(done) < target; });
  if (it == cumulativePixels.end()) return doneMs.back();
  return doneMs[std::size_t(it - cumulativePixels.begin())];
}

namespace sim {

void Run::done(Item item, int processor, double startUs, double endUs) {
  m_done.push_back({item, processor, startUs, endUs});
}

SimResult Run::finish(Scheduler policy, int processors) {
  SimResult r;
  r.policy = policy;
  r.processors = processors;
  r.overheadMs = m_overheadUs / kUsPerMs;
  r.steals = m_steals;
  r.stealAttempts = m_stealAttempts;
  if (m_done.size() != std::size_t(m_work.tasks()))
    throw std::logic_error("simulator: a policy left tile-levels unscheduled");
  std::stable_sort(m_done.begin(), m_done.end(), [](const Done& a, const Done& b) { return a.endUs < b.endUs; });
  std::int64_t pixels = 0;
  r.doneMs.reserve(m_done.size());
  r.cumulativePixels.reserve(m_done.size());
  for (std::size_t i = 0; i < m_done.size(); ++i) {
    const Done& d = m_done[i];
    const double endMs = d.endUs / kUsPerMs;
    pixels += m_work.pixels[index(d.item)];
    r.doneMs.push_back(endMs);
    r.cumulativePixels.push_back(pixels);
    r.makespanMs = std::max(r.makespanMs, endMs);
    if (d.item.level == 0) r.level0DoneMs = std::max(r.level0DoneMs, endMs);
    if (m_keepSchedule) {
      TaskRecord rec;
      rec.tileX = d.item.tile % m_work.tilesX;
      rec.tileY = d.item.tile / m_work.tilesX;
      rec.level = d.item.level;
      rec.thread = d.processor;
      rec.startMs = d.startUs / kUsPerMs;
      rec.endMs = endMs;
      rec.pixels = m_work.pixels[index(d.item)];
      rec.sequence = i;
      r.schedule.push_back(rec);
    }
  }
  return r;
}

SimResult simulateLevels(const SimWorkload& work, int processors, const SimOptions& options) {
  const CostModel& cost = options.cost;
  Run run(work, options.keepSchedule);
  using Free = std::pair<double, int>;  // (time the processor is free, processor): ties to the lower index
  double levelStartUs = 0;
  for (int level = 0; level < work.levels; ++level) {
    if (level > 0) {
      const double barrierUs = cost.barrierUs(processors);
      levelStartUs += barrierUs;
      run.overhead(barrierUs * processors);  // every processor sits in the barrier
    }
    std::priority_queue<Free, std::vector<Free>, std::greater<Free>> free;
    for (int p = 0; p < processors; ++p) free.push({levelStartUs, p});
    double levelEndUs = levelStartUs;
    for (int tile = 0; tile < work.tiles(); ++tile) {
      if (level >= work.tileLevels[std::size_t(tile)]) continue;  // a filled tile: never scheduled
      auto [atUs, p] = free.top();
      free.pop();
      const Item item{tile, level};
      const double startUs = atUs + cost.counterTakeUs;
      const double endUs = startUs + run.costUs(item);
      run.overhead(cost.counterTakeUs);
      run.done(item, p, startUs, endUs);
      levelEndUs = std::max(levelEndUs, endUs);
      free.push({endUs, p});
    }
    levelStartUs = levelEndUs;
  }
  return run.finish(Scheduler::Levels, processors);
}

SimResult simulateRaw(const SimWorkload& work, Scheduler policy, int processors, const SimOptions& options) {
  switch (policy) {
    case Scheduler::Levels: return simulateLevels(work, processors, options);
    case Scheduler::Queues: return simulateQueues(work, processors, options);
    case Scheduler::FlowGraph: return simulateFlowGraph(work, processors, options);
  }
  throw std::invalid_argument("simulator: unknown policy");
}

}  // namespace sim

namespace {

void setSpeedup(SimResult& r, double serialMs) {
  r.speedup = r.makespanMs > 0 ? serialMs / r.makespanMs : 1.0;
  r.efficiency = r.speedup / r.processors;
}

void checkArguments(const SimWorkload& work, int processors) {
  if (processors < 1)
    throw std::invalid_argument("simulator: processor count must be at least 1, got " + std::to_string(processors));
  work.validate();
}

}  // namespace

SimResult simulateSchedule(const SimWorkload& work, Scheduler policy, int processors, const SimOptions& options) {
  checkArguments(work, processors);
  SimResult r = sim::simulateRaw(work, policy, processors, options);
  SimOptions serialOptions = options;
  serialOptions.keepSchedule = false;
  setSpeedup(r, processors == 1 ? r.makespanMs : sim::simulateRaw(work, policy, 1, serialOptions).makespanMs);
  return r;
}

std::vector<SimResult> sweepSchedules(const SimWorkload& work, std::span<const int> processors,
                                      const SimOptions& options) {
  for (int p : processors) checkArguments(work, p);
  std::vector<SimResult> rows;
  for (Scheduler policy : kSimPolicies) {
    SimOptions serialOptions = options;
    serialOptions.keepSchedule = false;
    const double serialMs = sim::simulateRaw(work, policy, 1, serialOptions).makespanMs;
    for (int p : processors) {
      rows.push_back(sim::simulateRaw(work, policy, p, options));
      setSpeedup(rows.back(), serialMs);
    }
  }
  return rows;
}

}  // namespace tilecast
