find_package(Catch2 2 REQUIRED)
find_package(cppzmq REQUIRED)
include(Catch)

add_executable(tilecast_tests
  main.cpp
  engine/test_geometry.cpp
  engine/test_volume_io.cpp
  engine/test_sampler.cpp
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
catch_discover_tests(tilecast_tests
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  PROPERTIES SKIP_RETURN_CODE 4)

add_subdirectory(consumer)
add_subdirectory(cli)

# engine/src is ordered by layer as docs/ARCHITECTURE.md says; every include points down.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers.engine COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py ${PROJECT_SOURCE_DIR})
