/// @file
/// A scheduling simulator: how would a frame's measured tile-levels spread over P processors under
/// each of the engine's schedulers? It replays the measured cost of every tile-level on P virtual
/// processors with a stated cost model, so scheduling granularity and speed-up can be studied for
/// processor counts the machine at hand does not have (the paper's 63 processors, say).
///
/// Assumptions, stated once:
/// - A tile-level costs what it cost when measured (endMs − startMs), whatever P is: memory bandwidth,
///   caches and SMT are not modelled, so simulated speed-ups are upper bounds for bandwidth-bound frames.
/// - Scheduling costs only what CostModel says; a processor spends it before the task it schedules.
/// - Everything is deterministic: events at equal times run in the order they were posted, and ties
///   go to the lower processor index.
///
/// Policies (modelled on engine/src/schedulers.cpp):
/// - Levels: the tiles of level k are handed out one at a time from a shared counter; a barrier
///   separates levels (none after the last: the frame is done when its last tile-level is).
/// - Queues (Hancock & Hubbold): tiles dealt round-robin to min(P, tiles) local queues; a processor
///   renders one level of its front tile and moves the tile to its back; an idle processor takes
///   ceil(n/P) tiles from the front of the fullest queue. Tiles in flight (being rendered, or being
///   moved by a thief) cannot be stolen.
/// - FlowGraph: one ready heap per processor, as runFlowGraph: tiles dealt round-robin; a
///   processor takes its own best item (coarsest level, then the largest predicted cost from the
///   previous level's samples, then row-major), an idle one the most urgent top of any other heap;
///   a finished level puts the tile's next level into the finishing processor's heap. Nothing is
///   shared by all processors, so no take is serialised.
///
/// Thread safety: pure functions of their arguments.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "tilecast/frame.hpp"

namespace tilecast {

/// What scheduling costs beyond the tile-levels' own work, in microseconds of one processor's time.
/// The per-task costs are fitted to measured frames and frozen here: a one-thread frame's tile
/// phase minus its tile-levels' summed cost, per task (`bench/fit_schedule_model.py`, CT head,
/// 512×512, 5 levels, medians of 5; BENCHMARKS.md §2). With them the model predicts the measured
/// 2-thread tile phase of every scheduler within 1.1 %. Steals and barriers are too rare at two
/// threads to fit; theirs are round figures of the right order (a cache line fetched from another
/// core costs about 0.1 µs, and a steal or barrier round touches several).
struct CostModel {
  double flowGraphTaskUs = 0.72;    ///< FlowGraph: pop the own heap, spawn the level's body, run it
  double queuePopUs = 0.46;         ///< Queues: lock the local queue, pop the front, push the tile back
  double counterTakeUs = 0.47;      ///< Levels: take a tile of the level (parallel_for's range split)
  double stealUs = 5.0;             ///< Queues: one steal (lock two queues, move ceil(n/P) tiles); FlowGraph:
                                    ///< look at every heap's top, take one item, wake a thread
  double barrierUsPerRound = 10.0;  ///< Levels: a barrier costs this × ceil(log2 P) (a tree barrier)

  static CostModel zero() { return {0, 0, 0, 0, 0}; }
  double barrierUs(int processors) const;
};

/// The work of one frame: the cost and the new pixels of every tile-level.
/// Tile t is (t % tilesX, t / tilesX), as in the engine; entry [t * levels + level].
/// Tile t has levels 0 .. tileLevels[t] − 1: all `levels`, or only level 0 for an empty tile
/// (its fill, whose pixels are the whole tile); entries of levels a tile lacks are 0.
struct SimWorkload {
  int tilesX = 0, tilesY = 0, levels = 0;
  std::vector<double> costMs;
  std::vector<int> pixels;
  std::vector<std::uint64_t> samples;  ///< per tile-level, as costMs; may be empty (unknown)
  std::vector<int> tileLevels;

  /// From a complete frame's trace; the grid and level count are the largest indices + 1, and a
  /// tile whose level 0 is a fill has that level only. Throws std::invalid_argument if the trace
  /// is empty, misses or repeats a tile-level (a cancelled frame), holds a level of a filled tile
  /// other than its fill, or holds a record that ends before it starts.
  static SimWorkload fromTrace(std::span<const TaskRecord> trace);
  /// The same frame measured several times: each tile-level costs the median of its measured
  /// costs (its sample count is the first's), so a task the OS preempted in one run does not
  /// count as its cost. Throws std::invalid_argument if the runs differ in grid, levels or filled
  /// tiles, or if there are none.
  static SimWorkload medianOf(std::span<const SimWorkload> runs);
  /// Every tile's level k costs levelCostMs[k] and renders levelPixels[k] pixels (same lengths).
  static SimWorkload uniform(int tilesX, int tilesY, std::span<const double> levelCostMs,
                             std::span<const int> levelPixels);

  int tiles() const { return tilesX * tilesY; }
  int tasks() const;  ///< tile-levels to run
  double totalCostMs() const;
  /// The longest chain: a tile's levels run one after another, so no schedule beats this.
  double criticalPathMs() const;
  std::int64_t totalPixels() const;
  /// Throws std::invalid_argument if sizes disagree or a cost is negative or not finite.
  void validate() const;
};

/// How simulateSchedule models and what it keeps.
struct SimOptions {
  CostModel cost;
  bool keepSchedule = false;         ///< fill SimResult::schedule
};

/// One policy on one processor count: makespan, speed-up, completion curve.
struct SimResult {
  Scheduler policy = Scheduler::FlowGraph;
  int processors = 1;
  double makespanMs = 0;    ///< until the last tile-level is done
  double speedup = 1;       ///< makespan of the same policy at P = 1, divided by this one
  double efficiency = 1;    ///< speedup / P
  double level0DoneMs = 0;  ///< until every tile has its level 0
  double overheadMs = 0;    ///< scheduling time charged, summed over processors (barriers: × P)
  std::int64_t steals = 0;         ///< successful steals
  std::int64_t stealAttempts = 0;  ///< including failed ones
  /// Completion curve: doneMs ascending, cumulativePixels[i] = pixels done by doneMs[i].
  std::vector<double> doneMs;
  std::vector<std::int64_t> cumulativePixels;
  /// With SimOptions::keepSchedule: every simulated tile-level, thread = virtual processor, in
  /// completion order (sequence is that order), so it can be written with writeChromeTrace.
  std::vector<TaskRecord> schedule;

  /// When `fraction` (0..1) of the frame's pixels were done; 0 for a frame without pixels.
  double timeToFractionMs(double fraction) const;
};

/// Simulates one policy on P ≥ 1 processors (and on one, for the speed-up).
/// Throws std::invalid_argument for P < 1 or an invalid workload.
SimResult simulateSchedule(const SimWorkload& work, Scheduler policy, int processors, const SimOptions& options = {});

inline constexpr std::array<int, 9> kSweepProcessors = {1, 2, 4, 8, 16, 32, 48, 63, 64};
inline constexpr std::array<Scheduler, 3> kSimPolicies = {Scheduler::Levels, Scheduler::Queues, Scheduler::FlowGraph};

/// Every policy of kSimPolicies at every processor count, policy-major (all P of Levels first).
std::vector<SimResult> sweepSchedules(const SimWorkload& work, std::span<const int> processors = kSweepProcessors,
                                      const SimOptions& options = {});

}  // namespace tilecast
