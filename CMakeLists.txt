cmake_minimum_required(VERSION 3.25)
project(tilecast VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TILECAST_BUILD_TESTS "Build the Catch2 test suite" ON)
option(TILECAST_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)
option(TILECAST_NATIVE "Tune the build for this machine's CPU (-march=native)" OFF)
option(TILECAST_BUILD_VIEWER "Build the interactive viewer's window (GLFW, OpenGL, Dear ImGui), if they are found" ON)

# Instrument everything (libraries, tools, tests) with these sanitizers, e.g. address,undefined.
# The suite passes under it; tests/sanitizers/ holds the suppressions and says why each is there.
set(TILECAST_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (empty: none)")
option(TILECAST_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(TILECAST_SANITIZE)
  add_compile_options(-fsanitize=${TILECAST_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${TILECAST_SANITIZE})
endif()
if(TILECAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TILECAST_FUZZ needs clang (Debian's clang-14 and libfuzzer-14-dev): CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(GNUInstallDirs)
# Installed executables find the engine's shared library beside them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Warnings and optimisation flags live on an interface target so that they
# apply to our own code only, never to consumers of the installed package.
add_library(tilecast_flags INTERFACE)
target_compile_options(tilecast_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  # No fused multiply-add: the SIMD kernels and the scalar code must round alike on every target.
  -ffp-contract=off
  $<$<CONFIG:Release>:-O3>
  $<$<BOOL:${TILECAST_NATIVE}>:-march=native>)

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's OpenImageIO CMake config points at /usr/include/opencv4; pkg-config avoids that.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# Google Highway: the sample loop's SIMD, one build for every x86-64 with run-time dispatch.
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
# DICOM through GDCM (Debian's libgdcm-dev) rather than DCMTK: one package brings the codecs for
# every compressed transfer syntax we meet (JPEG baseline/lossless, JPEG-LS, JPEG 2000, RLE),
# reads data sets written without the preamble, and its CMake config works as installed.
# Its ImageReader asserts (and aborts, Debian builds it with assertions) on some inconsistent
# headers, e.g. an RTDOSE with FrameIncrementPointer but no NumberOfFrames, so the engine parses
# headers itself and hands GDCM's codecs only a checked gdcm::Image (engine/src/io/dicom_image.cpp).
find_package(GDCM REQUIRED)
# NIfTI through Debian's libnifti2-dev. Its NIFTIConfig.cmake names /usr/lib/libnifti2.so.2.1.0,
# which Debian installs under the multiarch directory, so find the library and header directly.
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
add_library(tilecast_nifti INTERFACE)
target_include_directories(tilecast_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(tilecast_nifti INTERFACE ${NIFTI2_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB m)

# The viewer's window needs GLFW, OpenGL and Dear ImGui (Debian: libglfw3-dev, libgl-dev,
# libimgui-dev, from tools/install-deps.sh). Without them everything else is built, and
# `tilecast view` says the window is missing.
if(TILECAST_BUILD_VIEWER)
  pkg_check_modules(GLFW IMPORTED_TARGET glfw3)
  pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
  set(OpenGL_GL_PREFERENCE GLVND)
  find_package(OpenGL)
  set(viewer_missing)
  if(NOT GLFW_FOUND)
    list(APPEND viewer_missing "GLFW (libglfw3-dev)")
  endif()
  if(NOT IMGUI_FOUND)
    list(APPEND viewer_missing "Dear ImGui (libimgui-dev)")
  endif()
  if(NOT OPENGL_FOUND)
    list(APPEND viewer_missing "OpenGL (libgl-dev)")
  endif()
  if(viewer_missing)
    list(JOIN viewer_missing ", " viewer_missing)
    message(WARNING "The viewer's window is not built: ${viewer_missing} not found. "
                    "Run tools/install-deps.sh, or configure with -DTILECAST_BUILD_VIEWER=OFF to silence this.")
    set(TILECAST_BUILD_VIEWER OFF)
  else()
    message(STATUS "The viewer's window is built (GLFW ${GLFW_VERSION}, Dear ImGui ${IMGUI_VERSION})")
  endif()
endif()

add_subdirectory(engine)
add_subdirectory(transport)
add_subdirectory(viewer)
add_subdirectory(tools)
if(TILECAST_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TILECAST_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# API documentation from the public headers' /// comments: `cmake --build build --target docs`.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  add_custom_target(docs
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/docs
    COMMAND ${CMAKE_COMMAND} -E env TILECAST_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}
            TILECAST_DOCS=${CMAKE_CURRENT_BINARY_DIR}/docs TILECAST_VERSION=${PROJECT_VERSION}
            TILECAST_VERSION_INCLUDE=${CMAKE_CURRENT_BINARY_DIR}/engine/include
            ${DOXYGEN_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/Doxyfile
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "API documentation in ${CMAKE_CURRENT_BINARY_DIR}/docs/api")
endif()

include(CMakePackageConfigHelpers)
write_basic_package_version_file(
  "${CMAKE_CURRENT_BINARY_DIR}/tilecastConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
configure_package_config_file(cmake/tilecastConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/tilecastConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/tilecast")
install(EXPORT tilecastTargets NAMESPACE tilecast::
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/tilecast")
install(FILES
  "${CMAKE_CURRENT_BINARY_DIR}/tilecastConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/tilecastConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/tilecast")
