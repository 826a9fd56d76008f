add_library(tilecast_engine SHARED
  src/geometry.cpp
  src/volume.cpp
  src/volume_cache.cpp
  src/io/io_util.cpp
  src/io/volume_io.cpp
  src/io/nrrd.cpp
  src/io/metaimage.cpp
  src/io/raw.cpp
  src/io/image_stack.cpp
  src/io/rescale.cpp
  src/io/dicom_object.cpp
  src/io/dicom_image.cpp
  src/io/dicom_series.cpp
  src/io/dicom_rtdose.cpp
  src/io/nifti.cpp
  src/io/dicom_rtstruct.cpp
  src/analysis/rasterize.cpp
  src/analysis/frame_of_reference.cpp
  src/analysis/dvh.cpp
  src/phantom.cpp
  src/transfer_function.cpp
  src/camera.cpp
  src/renderer.cpp
  src/reference_render.cpp
  src/frame_setup.cpp
  src/frame.cpp
  src/empty_tiles.cpp
  src/macrocells.cpp
  src/schedulers.cpp
  src/engine.cpp
  src/image_assembler.cpp
  src/refinement.cpp
  src/trace.cpp
  src/schedule_sim.cpp
  src/schedule_sim_events.cpp
  src/image.cpp
  src/image_metrics.cpp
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
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(tilecast_engine PUBLIC cxx_std_20)
target_link_libraries(tilecast_engine
  PRIVATE
    $<BUILD_INTERFACE:tilecast_flags>
    TBB::tbb
    PkgConfig::OIIO
    ZLIB::ZLIB
    nlohmann_json::nlohmann_json
    gdcmMSFF
    $<BUILD_INTERFACE:tilecast_nifti>)

install(TARGETS tilecast_engine EXPORT tilecastTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tilecast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
