find_package(Catch2 2 REQUIRED)
find_package(cppzmq REQUIRED)
include(Catch)

add_executable(tilecast_tests
  main.cpp
  engine/test_geometry.cpp
  engine/test_volume_io.cpp
  engine/test_sampler.cpp
  engine/test_cell_walk.cpp
  engine/test_packet.cpp
  engine/test_simd.cpp
  engine/test_ready_heaps.cpp
  engine/test_transfer_function.cpp
  engine/test_render_analytic.cpp
  engine/test_render_invariance.cpp
  engine/test_real_data.cpp
  engine/test_progressive.cpp
  engine/test_empty_tiles.cpp
  engine/test_schedule_sim.cpp
  engine/test_image_metrics.cpp
  engine/test_reference.cpp
  engine/test_stability.cpp
  engine/test_scene.cpp
  engine/test_fusion.cpp
  engine/test_clip.cpp
  engine/test_surfaces.cpp
  engine/test_tile_grid.cpp
  engine/test_check.cpp
  engine/test_quality.cpp
  engine/test_dicom.cpp
  engine/test_rtdose.cpp
  engine/test_rtstruct.cpp
  engine/test_nifti.cpp
  engine/test_dvh.cpp
  engine/test_parameters.cpp
  transport/test_packet.cpp
  transport/test_progressive_image.cpp
  transport/test_publisher.cpp
  transport/test_server.cpp
  transport/test_fetch.cpp
  transport/test_viewer_requests.cpp
  engine/test_histogram.cpp
  transport/test_server_hostile.cpp
  transport/test_subscriber_hostile.cpp
  transport/test_curve.cpp
)
target_link_libraries(tilecast_tests PRIVATE tilecast::engine tilecast::transport Catch2::Catch2 tilecast_flags PkgConfig::OIIO ZLIB::ZLIB TBB::tbb
  cppzmq nlohmann_json::nlohmann_json gdcmMSFF tilecast_nifti)
# The engine's internals (sampler, TF tables) are tested directly through its private headers.
target_include_directories(tilecast_tests PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_compile_definitions(tilecast_tests PRIVATE
  TILECAST_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
# Under -DTILECAST_SANITIZE every test runs with the checked-in suppressions (tests/sanitizers/).
set(TILECAST_TEST_ENVIRONMENT)
if(TILECAST_SANITIZE)
  set(TILECAST_TEST_ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_init_order=1"
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/lsan.supp:print_suppressions=0"
    "UBSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/ubsan.supp:print_stacktrace=1:halt_on_error=1")
endif()
# Gives every test of the calling folder that environment (each folder's CMakeLists calls it last).
function(tilecast_sanitizer_environment)
  get_property(dir_tests DIRECTORY PROPERTY TESTS)
  if(TILECAST_TEST_ENVIRONMENT AND dir_tests)
    set_tests_properties(${dir_tests} PROPERTIES ENVIRONMENT "${TILECAST_TEST_ENVIRONMENT}")
  endif()
endfunction()
# The same for the tests catch_discover_tests finds in TARGET once it is built. Its PROPERTIES
# cannot carry the environment: Catch2's script flattens them into one list, so ENVIRONMENT would
# keep only ASAN_OPTIONS and the suppression files would never be read. A script that CTest runs
# after the discovered tests are added sets it instead (call this after catch_discover_tests).
function(tilecast_sanitizer_environment_discovered target)
  if(NOT TILECAST_TEST_ENVIRONMENT)
    return()
  endif()
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_sanitizer_environment.cmake")
  file(WRITE "${script}"
    "if(${target}_TESTS)\n"
    "  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT [==[${TILECAST_TEST_ENVIRONMENT}]==])\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()
catch_discover_tests(tilecast_tests
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  PROPERTIES SKIP_RETURN_CODE 4)
tilecast_sanitizer_environment_discovered(tilecast_tests)
# The invariants and analytic checks once more on the other instruction sets: the scalar code, and
# AVX2 (the default run takes the best target the CPU has; a TILECAST_SIMD target the CPU lacks
# falls back to the best with a warning).
foreach(simd scalar avx2)
  add_test(NAME simd.${simd}.invariants
    COMMAND tilecast_tests "[invariance],[stability],[skip],[progressive],[analytic],[sampler],[reference]"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(simd.${simd}.invariants PROPERTIES ENVIRONMENT "TILECAST_SIMD=${simd};${TILECAST_TEST_ENVIRONMENT}")
endforeach()

# The viewer's model and link: no window needed.
add_executable(tilecast_viewer_tests
  main.cpp
  viewer/test_annotations.cpp
  viewer/test_frame_view.cpp
  viewer/test_orbit_view.cpp
  viewer/test_script.cpp
  viewer/test_server_link.cpp
  viewer/test_session.cpp
  viewer/test_tf_model.cpp
  viewer/test_view_stats.cpp)
target_link_libraries(tilecast_viewer_tests PRIVATE tilecast_viewer_net Catch2::Catch2 tilecast_flags)
catch_discover_tests(tilecast_viewer_tests
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  PROPERTIES SKIP_RETURN_CODE 4)
tilecast_sanitizer_environment_discovered(tilecast_viewer_tests)

# The window itself, under xvfb-run with Mesa's software OpenGL (skipped without an X server).
if(TILECAST_BUILD_VIEWER)
  add_test(NAME viewer.window
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer/window_test.sh $<TARGET_FILE:tilecast_cli>
            ${CMAKE_CURRENT_BINARY_DIR}/work-viewer-window)
  set_tests_properties(viewer.window PROPERTIES SKIP_RETURN_CODE 4 TIMEOUT 300)
endif()

add_subdirectory(consumer)
add_subdirectory(cli)
add_subdirectory(fuzz)

# engine/src is ordered by layer as docs/ARCHITECTURE.md says; every include points down.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers.engine COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py ${PROJECT_SOURCE_DIR})

tilecast_sanitizer_environment()
