# Run by the consumer.find_package test (see CMakeLists.txt here) with
#   TILECAST_BINARY_DIR  the build tree to install
#   CONSUMER_SOURCE_DIR  the consumer project
#   WORK_DIR             scratch space, emptied first: WORK_DIR/prefix and WORK_DIR/build
#   CONFIG               the build type (empty for none), GENERATOR, MAKE_PROGRAM, CXX_COMPILER
#   SANITIZE             the sanitizers the package was built with (its users must link them too)
#   SERIES_WRITER        tilecast_write_series, which writes the DICOM series the program loads
cmake_minimum_required(VERSION 3.25)

foreach(var TILECAST_BINARY_DIR CONSUMER_SOURCE_DIR WORK_DIR GENERATOR SERIES_WRITER)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run_consumer.cmake: -D${var}=... is required")
  endif()
endforeach()

set(prefix "${WORK_DIR}/prefix")
set(build "${WORK_DIR}/build")
# A previous run's install or cache must not make this one pass.
file(REMOVE_RECURSE "${prefix}" "${build}" "${WORK_DIR}/series")
file(MAKE_DIRECTORY "${prefix}" "${build}")

set(config_args)
if(NOT "${CONFIG}" STREQUAL "")
  set(config_args --config "${CONFIG}")
endif()

message(STATUS "consumer: installing ${TILECAST_BINARY_DIR} into ${prefix}")
execute_process(
  COMMAND "${CMAKE_COMMAND}" --install "${TILECAST_BINARY_DIR}" --prefix "${prefix}" ${config_args}
  OUTPUT_QUIET
  COMMAND_ERROR_IS_FATAL ANY)

set(configure_args -S "${CONSUMER_SOURCE_DIR}" -B "${build}" -G "${GENERATOR}"
    "-DCMAKE_PREFIX_PATH=${prefix}")
if(NOT "${CONFIG}" STREQUAL "")
  list(APPEND configure_args "-DCMAKE_BUILD_TYPE=${CONFIG}")
endif()
if(NOT "${MAKE_PROGRAM}" STREQUAL "")
  list(APPEND configure_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
endif()
if(NOT "${CXX_COMPILER}" STREQUAL "")
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()

if(NOT "${SANITIZE}" STREQUAL "")
  list(APPEND configure_args "-DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE}" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE}")
endif()

message(STATUS "consumer: configuring ${CONSUMER_SOURCE_DIR}")
execute_process(COMMAND "${CMAKE_COMMAND}" ${configure_args} COMMAND_ERROR_IS_FATAL ANY)

# CMAKE_PREFIX_PATH is searched first, but an older tilecast in a system prefix could still be
# picked up if ours were broken; make sure the package found is the one just installed.
file(STRINGS "${build}/CMakeCache.txt" found_dir REGEX "^tilecast_DIR:")
string(REGEX REPLACE "^tilecast_DIR:[A-Z]+=" "" found_dir "${found_dir}")
file(REAL_PATH "${prefix}" real_prefix)
if(EXISTS "${found_dir}")
  file(REAL_PATH "${found_dir}" found_dir)
endif()
string(FIND "${found_dir}" "${real_prefix}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "consumer: found tilecast in '${found_dir}', not under the fresh prefix '${real_prefix}'")
endif()

message(STATUS "consumer: building")
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${build}" ${config_args} COMMAND_ERROR_IS_FATAL ANY)

# Single-config generators put the program in the build dir, multi-config ones in a CONFIG folder.
set(program "${build}/tilecast_consumer")
if(NOT EXISTS "${program}" AND EXISTS "${build}/${CONFIG}/tilecast_consumer")
  set(program "${build}/${CONFIG}/tilecast_consumer")
endif()
set(series "${WORK_DIR}/series")
execute_process(COMMAND "${SERIES_WRITER}" "${series}" COMMAND_ERROR_IS_FATAL ANY)
message(STATUS "consumer: running ${program} ${series}")
execute_process(COMMAND "${program}" "${series}" COMMAND_ERROR_IS_FATAL ANY)
