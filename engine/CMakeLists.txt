# tilecast::engine: volumes, loaders, the ray caster, the progressive engine and its analysis tools.
# engine/src is ordered by layer, each folder using only those below it:
#   analysis > schedule > sink, render > setup > io > volume > core
configure_file(version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/tilecast/version.hpp" @ONLY)

add_library(tilecast_engine SHARED
  src/core/check.cpp
  src/core/geometry.cpp
  src/core/image.cpp
  src/core/refinement.cpp
  src/core/version.cpp
  src/volume/volume.cpp
  src/volume/volume_cache.cpp
  src/volume/macrocells.cpp
  src/volume/phantom.cpp
  src/io/io_util.cpp
  src/io/volume_io.cpp
  src/io/nrrd.cpp
  src/io/metaimage.cpp
  src/io/raw.cpp
  src/io/image_stack.cpp
  src/io/rescale.cpp
  src/io/dicom_object.cpp
  src/io/dicom_file_check.cpp
  src/io/dicom_image.cpp
  src/io/dicom_series.cpp
  src/io/dicom_rtdose.cpp
  src/io/nifti.cpp
  src/io/rt_struct.cpp
  src/setup/transfer_function.cpp
  src/setup/scene.cpp
  src/setup/tf_table.cpp
  src/setup/camera.cpp
  src/setup/render_settings.cpp
  src/setup/parameters.cpp
  src/setup/frame_setup.cpp
  src/setup/empty_cells.cpp
  src/setup/voxel_cells.cpp
  src/setup/overlay_field.cpp
  src/setup/empty_tiles.cpp
  src/render/reference_render.cpp
  src/render/quality.cpp
  src/render/simd.cpp
  src/sink/tile_sink.cpp
  src/sink/image_assembler.cpp
  src/schedule/ready_heaps.cpp
  src/schedule/schedulers.cpp
  src/schedule/frame_state.cpp
  src/schedule/frame.cpp
  src/schedule/frame_request.cpp
  src/schedule/frame_parameters.cpp
  src/schedule/frame_runner.cpp
  src/schedule/engine_core.cpp
  src/schedule/engine.cpp
  src/schedule/engine_tbb.cpp
  src/schedule/render.cpp
  src/analysis/image_metrics.cpp
  src/analysis/trace.cpp
  src/analysis/schedule_sim.cpp
  src/analysis/schedule_sim_events.cpp
  src/analysis/rasterize.cpp
  src/analysis/frame_of_reference.cpp
  src/analysis/dvh.cpp
  src/analysis/histogram.cpp
)
add_library(tilecast::engine ALIAS tilecast_engine)
set_target_properties(tilecast_engine PROPERTIES
  OUTPUT_NAME tilecast
  EXPORT_NAME engine
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(tilecast_engine
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(tilecast_engine PUBLIC cxx_std_20)
target_link_libraries(tilecast_engine
  PRIVATE
    $<BUILD_INTERFACE:tilecast_flags>
    TBB::tbb
    PkgConfig::OIIO
    PkgConfig::HWY
    ZLIB::ZLIB
    nlohmann_json::nlohmann_json
    gdcmMSFF
    $<BUILD_INTERFACE:tilecast_nifti>)

# For services that run frames in their own oneTBB arena (tilecast/engine_tbb.hpp).
add_library(tilecast_engine_tbb INTERFACE)
add_library(tilecast::engine_tbb ALIAS tilecast_engine_tbb)
set_target_properties(tilecast_engine_tbb PROPERTIES EXPORT_NAME engine_tbb)
target_link_libraries(tilecast_engine_tbb INTERFACE tilecast_engine TBB::tbb)

install(TARGETS tilecast_engine tilecast_engine_tbb EXPORT tilecastTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tilecast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/tilecast/version.hpp"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tilecast)
