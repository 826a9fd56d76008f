// Chrome traces round-trip; the scheduling simulator obeys the bounds every schedule must obey.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tilecast/schedule_sim.hpp"
#include "tilecast/trace.hpp"

using namespace tilecast;

namespace {

// A scratch file that is removed when the test ends.
struct TempFile {
  std::filesystem::path path;
  explicit TempFile(const std::string& name)
      : path(std::filesystem::temp_directory_path() / ("tilecast_test_" + name)) {}
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  void write(const std::string& text) const { std::ofstream(path) << text; }
};

FrameStats sampleFrame() {
  FrameStats s;
  s.epoch = 42;
  s.totalMs = 7.25;
  s.level0Ms = 1.5;
  s.threads = 3;
  s.samples = 123456789012ULL;
  for (int i = 0; i < 12; ++i) {
    TaskRecord r;
    r.tileX = i % 3;
    r.tileY = (i / 3) % 2;
    r.level = i / 6;
    r.thread = i % 3;
    r.startMs = 0.1 * i + 0.0123;
    r.endMs = r.startMs + 0.37 + 0.01 * i;
    r.samples = 1000ULL * std::uint64_t(i) + 7;
    r.pixels = 1 + 3 * r.level;
    r.sequence = std::uint64_t(i);
    s.trace.push_back(r);
  }
  return s;
}

const std::string kEventHead = R"js({"traceEvents":[{"name":"L0 (0,0)","cat":"tile-level","ph":"X","ts":1,"dur":2,"pid":1,)js";

// tilesX × tilesY tiles of `levels` levels, costs growing with the level (finer levels have more
// pixels), each tile's costs scaled by a pseudo-random factor in 0.5..1.5.
SimWorkload irregularWorkload(int tilesX, int tilesY, int levels) {
  std::vector<double> costs;
  std::vector<int> pixels;
  for (int k = 0; k < levels; ++k) {
    costs.push_back(0.01 * (1 << (2 * k)));
    pixels.push_back(k == 0 ? 1 : 3 << (2 * (k - 1)));
  }
  SimWorkload w = SimWorkload::uniform(tilesX, tilesY, costs, pixels);
  std::uint32_t x = 12345;
  for (int t = 0; t < w.tiles(); ++t) {
    x = x * 1664525u + 1013904223u;
    double factor = 0.5 + double(x >> 8) / double(1u << 24);
    for (int k = 0; k < levels; ++k) w.costMs[std::size_t(t * levels + k)] *= factor;
  }
  return w;
}

}  // namespace

TEST_CASE("a Chrome trace reads back as the records written", "[engine][trace]") {
  FrameStats s = sampleFrame();
  s.trace[2].fill = true;
  TempFile file("roundtrip.json");
  writeChromeTrace(s, file.path, "frame 42");
  std::vector<TaskRecord> back = readChromeTrace(file.path);
  REQUIRE(back.size() == s.trace.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    INFO("record " << i);
    const TaskRecord &a = s.trace[i], &b = back[i];
    CHECK(a.tileX == b.tileX);
    CHECK(a.tileY == b.tileY);
    CHECK(a.level == b.level);
    CHECK(a.thread == b.thread);
    CHECK(a.samples == b.samples);
    CHECK(a.pixels == b.pixels);
    CHECK(a.sequence == b.sequence);
    CHECK(a.fill == b.fill);
    CHECK(b.startMs == Approx(a.startMs).margin(1e-9));
    CHECK(b.endMs == Approx(a.endMs).margin(1e-9));
  }
  FrameStats frame = readChromeTraceFrame(file.path);
  CHECK(frame.epoch == 42);
  CHECK(frame.totalMs == 7.25);
  CHECK(frame.level0Ms == 1.5);
  CHECK(frame.threads == 3);
  CHECK(frame.samples == s.samples);
  CHECK(frame.tileLevels == 12);
  CHECK(frame.emptyTiles == 1);
}

TEST_CASE("a trace that cannot be written names the file", "[engine][trace]") {
  auto bad = std::filesystem::temp_directory_path() / "tilecast_no_such_dir" / "t.json";
  CHECK_THROWS_WITH(writeChromeTrace(sampleFrame(), bad, "x"), Catch::Contains("tilecast_no_such_dir"));
}

TEST_CASE("malformed trace files are rejected with the file and the field", "[engine][trace]") {
  TempFile file("malformed.json");
  auto rejects = [&](const std::string& text, const std::string& what) {
    file.write(text);
    INFO(text);
    CHECK_THROWS_WITH(readChromeTrace(file.path),
                      Catch::Contains(file.path.string()) && Catch::Contains(what));
  };
  rejects("{\"traceEvents\": [", "not valid JSON");
  rejects("{\"displayTimeUnit\": \"ms\"}", "'traceEvents' is missing");
  rejects("{\"traceEvents\": {}}", "'traceEvents' is not an array");
  rejects("{\"traceEvents\": []}", "no tile-level events");
  rejects(kEventHead + R"("tid":0,"args":{"tile_x":0,"tile_y":0,"samples":1,"pixels":1,"sequence":0}}]})",
          "event 0: 'args.level' is missing");
  rejects(kEventHead + R"("tid":0,"args":{"tile_x":0,"tile_y":0,"level":-1,"samples":1,"pixels":1,"sequence":0}}]})",
          "'args.level' is out of range");
  rejects(kEventHead + R"("tid":"a","args":{}}]})", "'tid' is not an integer");
  rejects(kEventHead + R"("tid":0}]})", "'args' is missing");
  rejects(kEventHead +
              R"("tid":0,"args":{"tile_x":0,"tile_y":0,"level":0,"samples":1,"pixels":1,"sequence":0,"fill":1}}]})",
          "'args.fill' is not a boolean");
  rejects(R"({"traceEvents":[{"ph":"M","name":"thread_name"},{"cat":"tile-level","ph":"X","ts":"1"}]})",
          "event 1: 'ts' is not a number");
  CHECK_THROWS_WITH(readChromeTrace(file.path.string() + ".absent"), Catch::Contains(".absent"));
}

TEST_CASE("a workload from a trace keeps the measured costs", "[engine][sim]") {
  FrameStats s = sampleFrame();
  SimWorkload w = SimWorkload::fromTrace(s.trace);
  CHECK(w.tilesX == 3);
  CHECK(w.tilesY == 2);
  CHECK(w.levels == 2);
  const TaskRecord& r = s.trace[7];  // tile (1,1) level 1
  CHECK(w.costMs[std::size_t((r.tileY * 3 + r.tileX) * 2 + r.level)] == Approx(r.endMs - r.startMs));
  s.trace.pop_back();
  CHECK_THROWS_WITH(SimWorkload::fromTrace(s.trace), Catch::Contains("cancelled"));
}

TEST_CASE("several runs of a frame cost the median of each tile-level's measurements", "[engine][sim]") {
  const SimWorkload a = irregularWorkload(4, 3, 3);
  SimWorkload b = a, c = a;
  b.costMs[5] = 40 * a.costMs[5];  // preempted in one run
  c.costMs[5] = 1.1 * a.costMs[5];
  c.costMs[7] = 0.5 * a.costMs[7];
  const std::vector<SimWorkload> runs = {a, b, c};
  const SimWorkload m = SimWorkload::medianOf(runs);
  CHECK(m.costMs[5] == 1.1 * a.costMs[5]);
  CHECK(m.costMs[7] == a.costMs[7]);
  CHECK(m.costMs[0] == a.costMs[0]);
  const std::vector<SimWorkload> two = {a, c};
  CHECK(SimWorkload::medianOf(two).costMs[7] == Approx(0.75 * a.costMs[7]));
  SimWorkload other = irregularWorkload(4, 3, 3);
  other.tileLevels[2] = 1;  // another frame: one more empty tile
  const std::vector<SimWorkload> mixed = {a, other};
  CHECK_THROWS_WITH(SimWorkload::medianOf(mixed), Catch::Contains("not of the same frame"));
  CHECK_THROWS_AS(SimWorkload::medianOf({}), std::invalid_argument);
}

TEST_CASE("a filled tile has one task: its finer levels are never scheduled", "[engine][sim]") {
  // Of sampleFrame's 3 × 2 tiles in 2 levels, tile (2,1) was empty: its level 0 is a fill.
  FrameStats s = sampleFrame();
  std::erase_if(s.trace, [](const TaskRecord& r) { return r.tileX == 2 && r.tileY == 1 && r.level == 1; });
  for (TaskRecord& r : s.trace)
    if (r.tileX == 2 && r.tileY == 1) {
      r.fill = true;
      r.pixels = 64;  // the whole tile
    }
  const SimWorkload w = SimWorkload::fromTrace(s.trace);
  CHECK(w.tileLevels == std::vector<int>{2, 2, 2, 2, 2, 1});
  CHECK(w.tasks() == 11);
  for (Scheduler policy : kSimPolicies)
    for (int p : {1, 2, 4}) {
      SimOptions o;
      o.keepSchedule = true;
      const SimResult r = simulateSchedule(w, policy, p, o);
      INFO("policy " << int(policy) << " P " << p);
      CHECK(r.schedule.size() == 11u);
      CHECK(std::none_of(r.schedule.begin(), r.schedule.end(),
                         [](const TaskRecord& t) { return t.tileX == 2 && t.tileY == 1 && t.level > 0; }));
      CHECK(r.cumulativePixels.back() == w.totalPixels());
    }
  // Without the fill mark the frame is incomplete; a fill's tile has no other level.
  FrameStats unmarked = s;
  for (TaskRecord& r : unmarked.trace) r.fill = false;
  CHECK_THROWS_WITH(SimWorkload::fromTrace(unmarked.trace), Catch::Contains("cancelled"));
  FrameStats both = sampleFrame();
  both.trace[5].fill = true;  // tile (2,1) level 0, whose level 1 is in the trace too
  CHECK_THROWS_WITH(SimWorkload::fromTrace(both.trace), Catch::Contains("fill"));
}

TEST_CASE("one processor takes the sum of the costs and the overheads", "[engine][sim]") {
  SimWorkload w = irregularWorkload(7, 5, 4);
  for (Scheduler policy : kSimPolicies) {
    SimResult r = simulateSchedule(w, policy, 1);
    INFO("policy " << int(policy));
    CHECK(r.makespanMs == Approx(w.totalCostMs() + r.overheadMs).epsilon(1e-12));
    CHECK(r.overheadMs > 0);
    CHECK(r.steals == 0);
    CHECK(r.speedup == 1);
  }
}

TEST_CASE("no simulated schedule beats the critical path or total work / P", "[engine][sim]") {
  SimWorkload w = irregularWorkload(9, 7, 4);
  std::vector<int> procs = {1, 2, 3, 4, 8, 16, 48, 63, 64, 100};
  for (const CostModel& cost : {CostModel{}, CostModel::zero()}) {
    SimOptions options;
    options.cost = cost;
    options.keepSchedule = true;
    for (const SimResult& r : sweepSchedules(w, procs, options)) {
      INFO("policy " << int(r.policy) << " P " << r.processors);
      CHECK(r.makespanMs >= w.criticalPathMs() * (1 - 1e-12));
      CHECK(r.makespanMs >= w.totalCostMs() / r.processors * (1 - 1e-12));
      CHECK(r.level0DoneMs <= r.makespanMs);
      CHECK(r.timeToFractionMs(0.25) <= r.timeToFractionMs(0.30));
      CHECK(r.timeToFractionMs(1.0) == r.makespanMs);
      // The schedule is a real one: each processor runs one task at a time, each tile's levels in order.
      REQUIRE(r.schedule.size() == std::size_t(w.tasks()));
      std::vector<double> processorFreeMs(std::size_t(r.processors), 0), tileDoneMs(std::size_t(w.tiles()), 0);
      std::vector<int> tileLevel(std::size_t(w.tiles()), 0);
      std::vector<TaskRecord> byStart = r.schedule;
      std::stable_sort(byStart.begin(), byStart.end(),
                       [](const TaskRecord& a, const TaskRecord& b) { return a.startMs < b.startMs; });
      bool overlaps = false, outOfOrder = false;
      for (const TaskRecord& t : byStart) {
        std::size_t tile = std::size_t(t.tileY * w.tilesX + t.tileX);
        overlaps |= t.startMs < processorFreeMs[std::size_t(t.thread)] - 1e-12;
        outOfOrder |= t.level != tileLevel[tile] || t.startMs < tileDoneMs[tile] - 1e-12;
        processorFreeMs[std::size_t(t.thread)] = t.endMs;
        tileDoneMs[tile] = t.endMs;
        tileLevel[tile] = t.level + 1;
      }
      CHECK_FALSE(overlaps);
      CHECK_FALSE(outOfOrder);
    }
  }
}

TEST_CASE("with uniform costs the makespan does not grow with P up to the tile count", "[engine][sim]") {
  // Proven for Levels (each level takes ceil(T/P)·c). Queues and FlowGraph are greedy when scheduling
  // is free (no processor idles while a task is ready), which makes this hold for them in practice;
  // with overheads it need not (Levels' barrier grows with log2 P while ceil(T/P) stays put).
  const std::vector<double> costs = {0.02, 0.02, 0.02};
  const std::vector<int> pixels = {1, 3, 12};
  SimWorkload w = SimWorkload::uniform(8, 6, costs, pixels);
  std::vector<int> procs;
  for (int p = 1; p <= w.tiles(); ++p) procs.push_back(p);
  SimOptions options;
  options.cost = CostModel::zero();
  std::vector<SimResult> rows = sweepSchedules(w, procs, options);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].policy != rows[i - 1].policy) continue;
    INFO("policy " << int(rows[i].policy) << " P " << rows[i].processors);
    CHECK(rows[i].makespanMs <= rows[i - 1].makespanMs * (1 + 1e-12));
  }
}

TEST_CASE("levels speed up linearly when P divides the tile count and scheduling is free", "[engine][sim]") {
  const std::vector<double> costs = {0.01, 0.03, 0.12, 0.48};
  const std::vector<int> pixels = {1, 3, 12, 48};
  SimWorkload w = SimWorkload::uniform(8, 8, costs, pixels);
  SimOptions options;
  options.cost = CostModel::zero();
  for (int p : {1, 2, 4, 8, 16, 32, 64}) {
    SimResult r = simulateSchedule(w, Scheduler::Levels, p, options);
    INFO("P " << p);
    CHECK(r.speedup == Approx(p).epsilon(1e-12));
    CHECK(r.efficiency == Approx(1).epsilon(1e-12));
  }
}

TEST_CASE("with uniform level-0 costs every policy has level 0 done at the bound", "[engine][sim]") {
  // With equal level-0 costs c and no overheads, some processor runs at least ceil(T/P) of the T
  // level-0 tasks, so no schedule finishes them before ceil(T/P)·c; Levels does exactly that, and so
  // does Queues (each queue renders all its level 0s first and, with T/P tiles each, nobody steals),
  // and so does FlowGraph, whose shared queue hands out every level-0 task before any finer one.
  const std::vector<double> costs = {0.01, 0.04, 0.16, 0.64};
  const std::vector<int> pixels = {1, 3, 12, 48};
  SimWorkload w = SimWorkload::uniform(16, 8, costs, pixels);
  SimOptions options;
  options.cost = CostModel::zero();
  for (int p : {1, 2, 4, 8, 16, 32, 64}) {
    INFO("P " << p);
    const double bound = std::ceil(double(w.tiles()) / p) * costs[0];
    double levels = simulateSchedule(w, Scheduler::Levels, p, options).level0DoneMs;
    double queues = simulateSchedule(w, Scheduler::Queues, p, options).level0DoneMs;
    double flow = simulateSchedule(w, Scheduler::FlowGraph, p, options).level0DoneMs;
    CHECK(levels == Approx(bound).epsilon(1e-12));
    CHECK(queues == Approx(bound).epsilon(1e-12));
    CHECK(flow == Approx(bound).epsilon(1e-12));
  }
}

TEST_CASE("the simulator is deterministic and rejects bad input", "[engine][sim]") {
  SimWorkload w = irregularWorkload(6, 6, 3);
  SimResult a = simulateSchedule(w, Scheduler::FlowGraph, 8), b = simulateSchedule(w, Scheduler::FlowGraph, 8);
  CHECK(a.makespanMs == b.makespanMs);
  CHECK(a.stealAttempts == b.stealAttempts);
  CHECK(a.doneMs == b.doneMs);
  CHECK_THROWS_AS(simulateSchedule(w, Scheduler::Queues, 0), std::invalid_argument);
  SimWorkload shortSamples = w;
  shortSamples.samples.assign(3, 1);  // the flow graph's ranking would read past them
  CHECK_THROWS_WITH(simulateSchedule(shortSamples, Scheduler::FlowGraph, 2), Catch::Contains("sample counts"));
  w.costMs[3] = -1;
  CHECK_THROWS_AS(simulateSchedule(w, Scheduler::Queues, 2), std::invalid_argument);
}
