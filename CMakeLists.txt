cmake_minimum_required(VERSION 3.25)
project(tilecast VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TILECAST_BUILD_TESTS "Build the Catch2 test suite" ON)
option(TILECAST_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)
option(TILECAST_NATIVE "Tune the build for this machine's CPU (-march=native)" OFF)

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
  $<$<CONFIG:Release>:-O3>
  $<$<BOOL:${TILECAST_NATIVE}>:-march=native>)

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's OpenImageIO CMake config points at /usr/include/opencv4; pkg-config avoids that.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(engine)
add_subdirectory(transport)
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
