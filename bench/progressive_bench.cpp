// Sweeps of the progressive engine: scheduling granularity, voxel layout and cancellation latency.
//
// Usage (the data folder defaults to the one beside the repo; TILECAST_DATA overrides it):
//   tilecast_bench_progressive granularity [--reps N] [--csv FILE]
//   tilecast_bench_progressive layout [--reps N]
//   tilecast_bench_progressive cancel [--reps N]
//
// Not Google Benchmark: one case is a whole progressive frame whose interesting numbers come from
// its trace (time to level 0, to 25% / 30% of the pixels, time outside tile-level tasks), so the
// program runs each case itself and reports medians over the repetitions, after one warm-up frame.
// Every frame goes to a sink that does nothing, so the numbers are the engine's alone.
// Without a data set the program says so and measures the 256³ Shepp–Logan phantom instead; the
// "dataset" lines say which volume the numbers belong to. Run on a quiet machine: the header
// prints /proc/loadavg before and after so a busy run can be recognised.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_machine.hpp"
#include "tilecast/engine.hpp"
#include "tilecast/tilecast.hpp"

namespace {

using tilecast::bench::median;
using tilecast::bench::utcNow;

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kProgram = "tilecast_bench_progressive";
constexpr const char* kFallbackSpec = "phantom:shepp-logan:256";
constexpr tilecast::ImageSize kImageSize{512, 512};

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// ---------------------------------------------------------------------------------------------
// Data sets and machine description

void printMachine(const char* mode) {
  std::printf("# %s %s\n", kProgram, mode);
  std::printf("# cpu: %s\n# hardware threads: %u\n# date: %s\n# loadavg at start: %s\n", tilecast::bench::cpuModel().c_str(),
              std::thread::hardware_concurrency(), utcNow().c_str(), tilecast::bench::loadAverage().c_str());
  std::printf("# image: %dx%d, sink: none (engine only)\n", kImageSize.width, kImageSize.height);
}

// CPU time used by *other* processes while a case ran: the whole machine's busy time from
// /proc/stat minus this process's own from /proc/self/stat (both in clock ticks). On a shared
// machine (compilers, other jobs), a case that shared it is measured again rather than reported.
class ForeignCpu {
 public:
  void start() { m_start = sample(); m_wall = Clock::now(); }
  // Other processes' CPU as a fraction of all cores over the interval (0 when unknown).
  double fraction() const {
    Sample now = sample();
    double wallTicks = msBetween(m_wall, Clock::now()) / 1000.0 * double(ticksPerSecond());
    double cores = std::max(1u, std::thread::hardware_concurrency());
    double foreign = double(now.machine - m_start.machine) - double(now.self - m_start.self);
    return wallTicks > 0 ? std::max(0.0, foreign) / (wallTicks * cores) : 0;
  }

 private:
  struct Sample {
    long long machine = 0, self = 0;
  };
  static long ticksPerSecond() { return 100; }  // USER_HZ on Linux
  static Sample sample() {
    Sample s;
    std::ifstream stat("/proc/stat");
    std::string cpu;
    long long user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
    stat >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
    s.machine = user + nice + system + irq + softirq + steal;
    std::ifstream self("/proc/self/stat");
    std::string text((std::istreambuf_iterator<char>(self)), std::istreambuf_iterator<char>());
    // Fields after the command name, which is in parentheses and may hold spaces.
    std::istringstream rest(text.substr(text.rfind(')') + 2));
    std::string field;
    for (int i = 3; i <= 13; ++i) rest >> field;
    long long utime = 0, stime = 0;
    rest >> utime >> stime;
    s.self = utime + stime;
    return s;
  }
  Sample m_start;
  Clock::time_point m_wall;
};

constexpr double kMaxForeign = 0.04;  // of all cores: more and the case is measured again
constexpr int kAttempts = 4;

// Runs `measure` until no other process took more than kMaxForeign of the machine, pausing between
// attempts, at most kAttempts times; returns the foreign share of the attempt that was kept.
template <class F> double measureQuietly(F&& measure, const char* what) {
  double foreign = 1;
  for (int attempt = 1; attempt <= kAttempts; ++attempt) {
    ForeignCpu monitor;
    monitor.start();
    measure();
    foreign = monitor.fraction();
    if (foreign <= kMaxForeign) break;
    std::fprintf(stderr, "  %s: other processes took %.0f%% of the CPU, %s\n", what, 100 * foreign,
                 attempt < kAttempts ? "measuring again in 15 s" : "keeping it (flagged)");
    if (attempt < kAttempts) std::this_thread::sleep_for(std::chrono::seconds(15));
  }
  return foreign;
}

void printLoadAtEnd() { std::printf("# loadavg at end: %s\n", tilecast::bench::loadAverage().c_str()); }

struct Dataset {
  std::string key;     // short name for tables and CSV
  std::string preset;  // transfer function preset
  std::shared_ptr<const tilecast::Volume> volume;
  std::string description;
};

std::string describe(const tilecast::Volume& volume) {
  const auto& g = volume.grid();
  return volume.name + " (" + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
         std::to_string(g.dims[2]) + " " + std::string(tilecast::toString(volume.type())) + ")";
}

// The file if it is there, the phantom (said on stderr and in the description) if it is not. A
// file that exists but does not load is an error, not a reason to measure something else.
Dataset loadDataset(const std::string& key, const std::string& relativePath, const std::string& preset) {
  const fs::path file = tilecast::bench::dataFolder() / relativePath;
  Dataset d{key, preset, nullptr, ""};
  if (fs::exists(file)) {
    d.volume = std::make_shared<const tilecast::Volume>(tilecast::loadVolume(file));
    d.description = describe(*d.volume);
  } else {
    std::cerr << kProgram << ": " << file.string() << " not found (set TILECAST_DATA to the data folder); "
              << "measuring " << kFallbackSpec << " instead\n";
    d.volume = std::make_shared<const tilecast::Volume>(tilecast::openVolume(kFallbackSpec));
    d.description = describe(*d.volume) + " [fallback, " + file.string() + " not found]";
  }
  return d;
}

Dataset ctHead(const std::string& preset) {
  return loadDataset("ct-head", "ct-head/CThead_256x256x113_int16_BE.raw.nhdr", preset);
}
// The CT presets are in HU and put the engine's 0..255 values far below bone; "mri" spans the
// volume's range and shows the block opaque enough to be a fair, early-terminating workload.
Dataset engineBlock() { return loadDataset("engine", "engine/engine_256x256x128_uint8.nhdr", "mri"); }

void printDataset(const Dataset& d) {
  std::printf("# dataset %s: %s, preset %s\n", d.key.c_str(), d.description.c_str(), d.preset.c_str());
}

// ---------------------------------------------------------------------------------------------
// Frames

class NullSink : public tilecast::TileSink {
 public:
  void deliver(const tilecast::TileLevel&) override {}
};

const char* schedulerName(tilecast::Scheduler s) {
  switch (s) {
    case tilecast::Scheduler::FlowGraph: return "flowgraph";
    case tilecast::Scheduler::Queues: return "queues";
    case tilecast::Scheduler::Levels: return "levels";
  }
  return "?";
}

constexpr tilecast::Scheduler kSchedulers[] = {tilecast::Scheduler::FlowGraph, tilecast::Scheduler::Queues,
                                               tilecast::Scheduler::Levels};

tilecast::FrameRequest baseRequest(const Dataset& d, const tilecast::Camera& camera) {
  tilecast::FrameRequest r;
  r.camera = camera;
  r.scene = tilecast::Scene::single(d.volume, tilecast::presetTransferFunction(d.preset, d.volume->range(), tilecast::guessHuOffset(*d.volume)));
  r.size = kImageSize;
  return r;
}

tilecast::FrameStats renderFrame(tilecast::Engine& engine, tilecast::FrameRequest request) {
  static std::uint64_t epoch = 0;
  request.epoch = ++epoch;
  tilecast::RenderHandle handle = engine.render(request, std::make_shared<NullSink>());
  handle.wait();
  tilecast::FrameStats stats = handle.stats();
  if (stats.cancelled) throw std::runtime_error("a benchmark frame was cancelled");
  return stats;
}

// ---------------------------------------------------------------------------------------------
// granularity

struct FrameMetrics {
  double totalMs = 0, level0Ms = 0, firstMs = 0, t25Ms = 0, t30Ms = 0;
  double overhead = 0;           // share of threads × wall time spent outside tile-level tasks
  double level0BeforeFinest = 0; // share of level-0 tile-levels delivered before the first finest one
  double samples = 0;
};

// When `fraction` of the image's pixels had been delivered.
double timeToFraction(std::vector<tilecast::TaskRecord> byEnd, double fraction, std::int64_t totalPixels) {
  std::sort(byEnd.begin(), byEnd.end(),
            [](const tilecast::TaskRecord& a, const tilecast::TaskRecord& b) { return a.endMs < b.endMs; });
  const double goal = fraction * double(totalPixels);
  double sum = 0;
  for (const auto& r : byEnd) {
    sum += r.pixels;
    if (sum >= goal) return r.endMs;
  }
  return byEnd.empty() ? 0 : byEnd.back().endMs;
}

FrameMetrics metricsOf(const tilecast::FrameStats& s, const tilecast::Refinement& ref) {
  FrameMetrics m;
  m.totalMs = s.totalMs;
  m.level0Ms = s.level0Ms;
  m.samples = double(s.samples);
  const std::int64_t totalPixels = std::int64_t(kImageSize.width) * kImageSize.height;
  m.t25Ms = timeToFraction(s.trace, 0.25, totalPixels);
  m.t30Ms = timeToFraction(s.trace, 0.30, totalPixels);
  m.firstMs = s.totalMs;
  double busy = 0;
  std::uint64_t firstFinest = UINT64_MAX;
  for (const auto& r : s.trace) {
    busy += r.endMs - r.startMs;
    m.firstMs = std::min(m.firstMs, r.endMs);
    if (r.level == ref.levels - 1) firstFinest = std::min(firstFinest, r.sequence);
  }
  m.overhead = s.totalMs > 0 ? 1.0 - busy / (double(s.threads) * s.totalMs) : 0;
  int level0 = 0, level0Early = 0;
  for (const auto& r : s.trace) {
    if (r.level != 0) continue;
    ++level0;
    level0Early += r.sequence < firstFinest;
  }
  m.level0BeforeFinest = level0 ? double(level0Early) / level0 : 0;
  return m;
}

FrameMetrics medianOf(const std::vector<FrameMetrics>& v) {
  auto pick = [&](double FrameMetrics::*field) {
    std::vector<double> x;
    for (const auto& m : v) x.push_back(m.*field);
    return median(x);
  };
  FrameMetrics m;
  for (auto field : {&FrameMetrics::totalMs, &FrameMetrics::level0Ms, &FrameMetrics::firstMs, &FrameMetrics::t25Ms,
                     &FrameMetrics::t30Ms, &FrameMetrics::overhead, &FrameMetrics::level0BeforeFinest,
                     &FrameMetrics::samples})
    m.*field = pick(field);
  return m;
}

struct GranularityRow {
  std::string dataset, preset;
  int tile = 0, levels = 0;
  tilecast::Scheduler scheduler{};
  int threads = 0;
  FrameMetrics m;
  double efficiency = -1;  // T1 / (2 T2), on the 2-thread row
  double foreign = 0;      // other processes' share of the CPU while it was measured
};

int runGranularity(int reps, const std::string& csvPath) {
  printMachine("granularity");
  std::printf("# camera: orbit azimuth 30, elevation 20, zoom 1.3; medians over %d reps after 1 warm-up\n", reps);
  std::printf("# a case during which other processes took > %.0f%% of the CPU is measured again (up to %d times)\n",
              100 * kMaxForeign, kAttempts);
  std::vector<Dataset> datasets{ctHead("ct-bone"), engineBlock()};
  for (const auto& d : datasets) printDataset(d);
  const int tileSizes[] = {4, 8, 16, 32, 64};

  std::vector<GranularityRow> rows;
  for (const auto& d : datasets) {
    const tilecast::Camera camera = tilecast::Camera::orbit(d.volume->grid(), 30, 20, 1.3);
    for (int threads : {1, 2}) {
      tilecast::Engine engine(tilecast::Scene::single(d.volume), tilecast::EngineOptions{threads});
      for (int tile : tileSizes)
        for (auto scheduler : kSchedulers) {
          tilecast::FrameRequest request = baseRequest(d, camera);
          request.refinement = tilecast::Refinement::fromTileSize(tile);
          request.scheduler = scheduler;
          request.recordTrace = true;
          std::vector<FrameMetrics> runs;
          std::string what = d.key + " threads " + std::to_string(threads) + " tile " + std::to_string(tile) + " " +
                             schedulerName(scheduler);
          double foreign = measureQuietly(
              [&] {
                runs.clear();
                renderFrame(engine, request);  // warm-up
                for (int rep = 0; rep < reps; ++rep)
                  runs.push_back(metricsOf(renderFrame(engine, request), request.refinement));
              },
              what.c_str());
          rows.push_back({d.key, d.preset, tile, request.refinement.levels, scheduler, threads, medianOf(runs), -1,
                          foreign});
          std::fprintf(stderr, "  %s: %.1f ms (foreign CPU %.1f%%)\n", what.c_str(), rows.back().m.totalMs,
                       100 * foreign);
        }
    }
  }
  for (auto& r2 : rows) {
    if (r2.threads != 2) continue;
    for (const auto& r1 : rows)
      if (r1.threads == 1 && r1.dataset == r2.dataset && r1.tile == r2.tile && r1.scheduler == r2.scheduler)
        r2.efficiency = r1.m.totalMs / (2 * r2.m.totalMs);
  }

  std::printf("\n%-8s %4s %3s %-9s %3s %9s %9s %9s %9s %9s %8s %8s %7s %7s\n", "dataset", "tile", "L", "scheduler", "thr",
              "total_ms", "level0", "first", "t25", "t30", "overhead", "l0first", "eff2", "foreign");
  for (const auto& r : rows) {
    char eff[16] = "";
    if (r.efficiency >= 0) std::snprintf(eff, sizeof eff, "%.3f", r.efficiency);
    std::printf("%-8s %4d %3d %-9s %3d %9.1f %9.1f %9.2f %9.1f %9.1f %8.3f %8.3f %7s %6.1f%%\n", r.dataset.c_str(),
                r.tile, r.levels, schedulerName(r.scheduler), r.threads, r.m.totalMs, r.m.level0Ms, r.m.firstMs,
                r.m.t25Ms, r.m.t30Ms, r.m.overhead, r.m.level0BeforeFinest, eff, 100 * r.foreign);
  }
  printLoadAtEnd();

  if (!csvPath.empty()) {
    std::ofstream csv(csvPath);
    if (!csv) throw std::runtime_error("cannot write " + csvPath);
    csv << "dataset,preset,tile,levels,scheduler,threads,reps,total_ms,level0_ms,first_ms,t25_ms,t30_ms,"
           "overhead,level0_before_finest,efficiency2,samples,foreign_cpu\n";
    for (const auto& r : rows) {
      char line[512];
      std::snprintf(line, sizeof line, "%s,%s,%d,%d,%s,%d,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,", r.dataset.c_str(),
                    r.preset.c_str(), r.tile, r.levels, schedulerName(r.scheduler), r.threads, reps, r.m.totalMs,
                    r.m.level0Ms, r.m.firstMs, r.m.t25Ms, r.m.t30Ms, r.m.overhead, r.m.level0BeforeFinest);
      csv << line;
      if (r.efficiency >= 0) csv << r.efficiency;
      csv << "," << static_cast<std::uint64_t>(r.m.samples) << "," << r.foreign << "\n";
    }
    std::printf("# csv: %s\n", csvPath.c_str());
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// layout

struct LayoutCase {
  tilecast::VoxelLayout layout;
  int blockSize;
  std::string name() const {
    return layout == tilecast::VoxelLayout::Linear ? std::string("linear") : "blocked" + std::to_string(blockSize);
  }
};

struct View {
  std::string name;
  double azimuthDeg, elevationDeg;
};

int runLayout(int reps) {
  printMachine("layout");
  std::printf("# one-shot frames (1 level, 16-pixel tiles), flowgraph scheduler; medians over %d reps, "
              "layouts interleaved within each rep\n", reps);
  std::vector<Dataset> datasets{ctHead("ct-bone"), engineBlock()};
  for (const auto& d : datasets) printDataset(d);
  // Elevation 90 turns the default view (along the grid's j axis) onto the slice axis k, which is
  // the worst case for the linear layout: consecutive samples are a whole slice apart.
  const std::vector<View> views{{"along-z", 0, 90}, {"oblique", 35, 25}};
  std::vector<LayoutCase> layouts{{tilecast::VoxelLayout::Linear, 0}};
  for (int b : {4, 5, 8, 16}) layouts.push_back({tilecast::VoxelLayout::Blocked, b});

  struct Row {
    std::string dataset, view, layout;
    int threads;
    double ms, speedup;
  };
  struct BuildRow {
    std::string dataset, layout;
    int threads;
    double firstMs, nextMs;
  };
  std::vector<Row> rows;
  std::vector<BuildRow> builds;
  double worstForeign = 0;
  for (const auto& d : datasets) {
    for (const auto& v : views) {
      tilecast::Camera c = tilecast::Camera::orbit(d.volume->grid(), v.azimuthDeg, v.elevationDeg, 1.3);
      tilecast::Vec3 f = tilecast::normalize(c.lookAt - c.eye);
      std::printf("# %s view %s: camera forward (%.3f, %.3f, %.3f) in world = voxel axes\n", d.key.c_str(),
                  v.name.c_str(), f.x, f.y, f.z);
    }
    for (int threads : {1, 2}) {
      tilecast::Engine engine(tilecast::Scene::single(d.volume), tilecast::EngineOptions{threads});
      auto request = [&](const View& v, const LayoutCase& l) {
        tilecast::FrameRequest r = baseRequest(d, tilecast::Camera::orbit(d.volume->grid(), v.azimuthDeg, v.elevationDeg, 1.3));
        r.refinement = tilecast::Refinement::fromLevels(1);
        r.layout = l.layout;
        r.blockSize = l.blockSize ? l.blockSize : 8;
        return r;
      };
      // The first frame with a block size builds the engine's blocked copy; the next one reuses it.
      for (const auto& l : layouts) {
        double first = renderFrame(engine, request(views[0], l)).totalMs;
        double next = renderFrame(engine, request(views[0], l)).totalMs;
        if (l.layout == tilecast::VoxelLayout::Blocked) builds.push_back({d.key, l.name(), threads, first, next});
      }
      std::map<std::pair<std::size_t, std::size_t>, std::vector<double>> times;
      std::map<std::size_t, std::uint64_t> samplesOf;  // per view: every layout must take the same samples
      for (int rep = 0; rep < reps; ++rep) {
        // One round is every view × layout once; a disturbed round is measured again.
        std::map<std::pair<std::size_t, std::size_t>, double> round;
        std::string what = d.key + " threads " + std::to_string(threads) + " rep " + std::to_string(rep);
        worstForeign = std::max(worstForeign, measureQuietly(
            [&] {
              for (std::size_t vi = 0; vi < views.size(); ++vi)
                for (std::size_t li = 0; li < layouts.size(); ++li) {
                  tilecast::FrameStats s = renderFrame(engine, request(views[vi], layouts[li]));
                  round[{vi, li}] = s.totalMs;
                  auto [it, fresh] = samplesOf.emplace(vi, s.samples);
                  if (!fresh && it->second != s.samples)
                    std::fprintf(stderr, "%s: warning: %s takes %llu samples, linear %llu\n", kProgram,
                                 layouts[li].name().c_str(), (unsigned long long)s.samples,
                                 (unsigned long long)it->second);
                }
            },
            what.c_str()));
        for (const auto& [key, ms] : round) times[key].push_back(ms);
      }
      for (std::size_t vi = 0; vi < views.size(); ++vi) {
        double linear = median(times[{vi, 0}]);
        for (std::size_t li = 0; li < layouts.size(); ++li) {
          double ms = median(times[{vi, li}]);
          rows.push_back({d.key, views[vi].name, layouts[li].name(), threads, ms, linear / ms});
        }
      }
      std::fprintf(stderr, "  %s threads %d done\n", d.key.c_str(), threads);
    }
  }

  std::printf("\nspeed-up = linear ms / layout ms (> 1: faster than linear)\n");
  std::printf("%-8s %-8s %-10s %3s %9s %8s\n", "dataset", "view", "layout", "thr", "ms", "speedup");
  for (const auto& r : rows)
    std::printf("%-8s %-8s %-10s %3d %9.1f %8.3f\n", r.dataset.c_str(), r.view.c_str(), r.layout.c_str(), r.threads,
                r.ms, r.speedup);

  std::printf("\nblocked copy build: first frame with the block size vs the next (view along-z)\n");
  std::printf("%-8s %-10s %3s %9s %9s %9s\n", "dataset", "layout", "thr", "first_ms", "next_ms", "build_ms");
  for (const auto& b : builds)
    std::printf("%-8s %-10s %3d %9.1f %9.1f %9.1f\n", b.dataset.c_str(), b.layout.c_str(), b.threads, b.firstMs,
                b.nextMs, b.firstMs - b.nextMs);

  // The recommendation: the block size with the best geometric-mean speed-up over all cases.
  std::map<std::string, std::pair<double, int>> score;
  for (const auto& r : rows)
    if (r.layout != "linear") {
      score[r.layout].first += std::log(r.speedup);
      ++score[r.layout].second;
    }
  std::string best;
  double bestMean = -1e9;
  std::printf("\ngeometric-mean speed-up over datasets, views and thread counts:\n");
  for (const auto& [name, s] : score) {
    double gm = std::exp(s.first / s.second);
    std::printf("  %-10s %.3f\n", name.c_str(), gm);
    if (s.first / s.second > bestMean) {
      bestMean = s.first / s.second;
      best = name;
    }
  }
  std::printf("winner: %s (geometric-mean speed-up %.3f over linear)\n", best.c_str(), std::exp(bestMean));
  std::printf("# worst share of the CPU taken by other processes in a kept round: %.1f%%\n", 100 * worstForeign);
  printLoadAtEnd();
  return 0;
}

// ---------------------------------------------------------------------------------------------
// cancel

int runCancel(int reps) {
  printMachine("cancel");
  const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
  std::printf("# ct-glass, tile 8 (4 levels), %d engine threads; cancel at >= 10%% of the pixels, "
              "%d reps per scheduler\n", threads, reps);
  Dataset d = ctHead("ct-glass");
  printDataset(d);
  tilecast::Engine engine(tilecast::Scene::single(d.volume), tilecast::EngineOptions{threads});
  const tilecast::Camera camera = tilecast::Camera::orbit(d.volume->grid(), 30, 20, 1.3);

  std::printf("\n%-9s %9s %10s %10s %10s %10s %10s %8s\n", "scheduler", "full_ms", "at_cancel", "call_med",
              "idle_med", "idle_p90", "idle_max", "foreign");
  for (auto scheduler : kSchedulers) {
    tilecast::FrameRequest request = baseRequest(d, camera);
    request.refinement = tilecast::Refinement::fromTileSize(8);
    request.scheduler = scheduler;
    double fullMs = renderFrame(engine, request).totalMs;  // warm-up, and the scale of the work
    std::vector<double> callMs, idleMs, progressAtCancel;
    ForeignCpu monitor;
    monitor.start();
    for (int rep = 0; rep < reps; ++rep) {
      request.epoch += 1;
      tilecast::RenderHandle handle = engine.render(request, std::make_shared<NullSink>());
      while (handle.progress() < 0.10 && !handle.done()) std::this_thread::yield();
      progressAtCancel.push_back(handle.progress());
      auto t0 = Clock::now();
      handle.cancel();
      auto t1 = Clock::now();
      handle.wait();
      auto t2 = Clock::now();
      if (!handle.stats().cancelled) std::fprintf(stderr, "%s: warning: frame finished before the cancel\n", kProgram);
      callMs.push_back(msBetween(t0, t1));
      idleMs.push_back(msBetween(t0, t2));
    }
    const double foreign = monitor.fraction();
    std::vector<double> sorted = idleMs;
    std::sort(sorted.begin(), sorted.end());
    double p90 = sorted[std::min(sorted.size() - 1, std::size_t(0.9 * double(sorted.size())))];
    std::printf("%-9s %9.1f %10.3f %10.3f %10.3f %10.3f %10.3f %7.1f%%\n", schedulerName(scheduler), fullMs,
                median(progressAtCancel), median(callMs), median(idleMs), p90, sorted.back(), 100 * foreign);
  }
  std::printf("(at_cancel: median fraction of pixels delivered when cancel() was called; call: time inside "
              "cancel(); idle: cancel() to wait() returning, ms;\n"
              " foreign: other processes' share of the CPU during the reps)\n");
  printLoadAtEnd();
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: %s granularity [--reps N] [--csv FILE]\n"
               "       %s layout [--reps N]\n"
               "       %s cancel [--reps N]\n",
               kProgram, kProgram, kProgram);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string mode = argv[1];
  int reps = mode == "cancel" ? 20 : 5;
  std::string csv;
  for (int i = 2; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--reps" && i + 1 < argc) {
      reps = std::atoi(argv[++i]);
      if (reps < 1) return usage();
    } else if (arg == "--csv" && i + 1 < argc && mode == "granularity") {
      csv = argv[++i];
    } else {
      return usage();
    }
  }
  try {
    if (mode == "granularity") return runGranularity(reps, csv);
    if (mode == "layout") return runLayout(reps);
    if (mode == "cancel") return runCancel(reps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", kProgram, e.what());
    return 1;
  }
  return usage();
}
