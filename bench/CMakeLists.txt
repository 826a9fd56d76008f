# Benchmarks are built with the project so they keep compiling, but CTest never runs them:
# their numbers mean something only on a quiet machine, run by hand.
find_package(benchmark 1.6 QUIET)
if(benchmark_FOUND)
  add_executable(tilecast_bench_render render_bench.cpp)
  target_link_libraries(tilecast_bench_render PRIVATE tilecast::engine benchmark::benchmark tilecast_flags)
  target_compile_definitions(tilecast_bench_render PRIVATE
    TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
    TILECAST_BUILD_CONFIG="$<CONFIG>")
else()
  message(STATUS "tilecast: Google Benchmark not found (Debian: libbenchmark-dev); tilecast_bench_render is not built")
endif()

# What the machine could do at best per sample (BENCHMARKS §9): bandwidth, gathers, a minimal loop.
add_executable(tilecast_bench_limit sample_limit.cpp)
target_include_directories(tilecast_bench_limit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tilecast_bench_limit PRIVATE PkgConfig::HWY tilecast_flags)
target_compile_definitions(tilecast_bench_limit PRIVATE
  TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Sweeps of the progressive engine (granularity, layout, cancel); a plain program, not Google Benchmark.
add_executable(tilecast_bench_progressive progressive_bench.cpp)
target_link_libraries(tilecast_bench_progressive PRIVATE tilecast::engine tilecast_flags)
target_compile_definitions(tilecast_bench_progressive PRIVATE
  TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  TILECAST_BUILD_CONFIG="$<CONFIG>")

# Response time over emulated links, overlapped vs one packet; bytes per codec and batching.
add_executable(tilecast_bench_stream stream_bench.cpp)
target_link_libraries(tilecast_bench_stream PRIVATE tilecast::engine tilecast::transport tilecast_flags)
target_compile_definitions(tilecast_bench_stream PRIVATE
  TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Time per frame against error versus the double-precision reference (step, ERT, skipping,
# pre-integration, float vs double); plot with plot_accuracy.py.
add_executable(tilecast_bench_accuracy accuracy_bench.cpp)
target_link_libraries(tilecast_bench_accuracy PRIVATE tilecast::engine tilecast_flags)
target_compile_definitions(tilecast_bench_accuracy PRIVATE
  TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  TILECAST_BUILD_CONFIG="$<CONFIG>")

# The soak test (docs/RELIABILITY.md): 16 viewers of every kind of behaviour, 1000 frames, every
# completed frame checked against the offline render. Run by hand.
add_executable(tilecast_soak soak/soak.cpp)
target_link_libraries(tilecast_soak PRIVATE tilecast::engine tilecast::transport tilecast_flags)
