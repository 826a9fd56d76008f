// Frame times of the CPU ray caster on the CT head at 512×512.
//
// Usage (medians over five runs of each case; the data folder defaults to the one beside the repo):
//   tilecast_bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   TILECAST_DATA=/path/to/data tilecast_bench_render --benchmark_filter='ct-bone'
//
// Cases: presets ct-bone (mostly opaque, so early ray termination matters) and ct-glass (very
// transparent: every ray marches through the whole volume), shading on and off, 1 and 2 render
// threads. The camera, step and volume are fixed, so two runs on one machine do the same work.
// Time is wall-clock (a frame is done when its last tile is), in ms per frame; "samples" is the
// volume sample rate and "rays" the rays per frame that met the volume.
// Without the CT head the program says so and measures the 256³ Shepp–Logan phantom instead;
// the "dataset" line of the context says which one the numbers belong to.
// Google Benchmark may warn that *its* library was built as DEBUG (Debian's package is); the
// "tilecast_build" line is the build type of the renderer being measured.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "bench_machine.hpp"
#include "tilecast/tilecast.hpp"

namespace {

namespace fs = std::filesystem;

constexpr const char* kCtHeadFile = "ct-head/CThead_256x256x113_int16_BE.raw.nhdr";
constexpr const char* kFallbackSpec = "phantom:shepp-logan:256";
constexpr tilecast::ImageSize kImageSize{512, 512};

std::string describe(const tilecast::Volume& volume) {
  const auto& g = volume.grid();
  std::string dims = std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" + std::to_string(g.dims[2]);
  return volume.name + " (" + dims + " " + std::string(tilecast::toString(volume.type())) + ")";
}

struct Case {
  std::string preset;
  bool shade;
  int threads;
};

// One frame per iteration. The transfer function and camera are built once, outside the timing.
// A failure skips this case with its message rather than ending the whole run.
void renderFrames(benchmark::State& state, const std::shared_ptr<const tilecast::Volume>& shared, const Case& c) {
  const tilecast::Volume& volume = *shared;
  tilecast::TransferFunction tf;
  try {
    tf = tilecast::presetTransferFunction(c.preset, volume.range(), tilecast::guessHuOffset(volume));
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const tilecast::Scene scene = tilecast::Scene::single(shared, tf);
  const tilecast::Camera camera = tilecast::Camera::orbit(volume.grid(), 0, 0, 1);
  tilecast::RenderSettings settings;
  settings.shade = c.shade;
  settings.threads = c.threads;

  std::uint64_t samples = 0, rays = 0;
  for (auto _ : state) {
    tilecast::RenderStats stats;
    try {
      tilecast::Image image = tilecast::render(scene, camera, settings, kImageSize, &stats);
      benchmark::DoNotOptimize(image.rgba.data());
      benchmark::ClobberMemory();
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
      break;
    }
    if (stats.rays == 0) {
      state.SkipWithError("no ray met the volume: the camera or the data is wrong");
      break;
    }
    samples += stats.samples;
    rays += stats.rays;
  }
  state.counters["samples"] = benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["rays"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kAvgIterations);
  state.counters["samples/ray"] =
      benchmark::Counter(rays ? static_cast<double>(samples) / static_cast<double>(rays) : 0.0);
}

struct BenchVolume {
  tilecast::Volume volume;
  std::string note;  // why this volume, when it is not the one asked for
};

// The CT head if it is there; the phantom (said on stderr and in the context) if it is not. A CT
// head that exists but does not load is an error, not a reason to measure something else.
BenchVolume loadBenchVolume() {
  const fs::path file = tilecast::bench::dataFolder() / kCtHeadFile;
  if (fs::exists(file)) return {tilecast::loadVolume(file), ""};
  std::cerr << "tilecast_bench_render: " << file.string() << " not found (set TILECAST_DATA to the data folder); "
            << "measuring " << kFallbackSpec << " instead\n";
  return {tilecast::openVolume(kFallbackSpec), std::string("fallback, CT head not found at ") + file.string()};
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  BenchVolume loaded;
  try {
    loaded = loadBenchVolume();
  } catch (const std::exception& e) {
    std::cerr << "tilecast_bench_render: " << e.what() << "\n";
    return 1;
  }

  const auto shared = std::make_shared<const tilecast::Volume>(std::move(loaded.volume));
  const tilecast::Volume& volume = *shared;
  std::string dataset = describe(volume);
  if (!loaded.note.empty()) dataset += " [" + loaded.note + "]";
  benchmark::AddCustomContext("dataset", dataset);
  benchmark::AddCustomContext("image", std::to_string(kImageSize.width) + "x" + std::to_string(kImageSize.height));
  benchmark::AddCustomContext("hardware_threads", std::to_string(std::thread::hardware_concurrency()));
  benchmark::AddCustomContext("cpu_model", tilecast::bench::cpuModel());
  benchmark::AddCustomContext("tilecast_build", TILECAST_BUILD_CONFIG[0] ? TILECAST_BUILD_CONFIG : "unspecified");

  for (const char* preset : {"ct-bone", "ct-glass"})
    for (bool shade : {true, false})
      for (int threads : {1, 2}) {
        Case c{preset, shade, threads};
        std::string name = std::string("render/") + preset + (shade ? "/shaded" : "/unshaded") +
                           "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(name.c_str(), [&shared, c](benchmark::State& state) {
          renderFrames(state, shared, c);
        })->UseRealTime()->Unit(benchmark::kMillisecond);
      }

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
