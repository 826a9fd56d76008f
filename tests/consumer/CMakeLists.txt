# Builds and runs a tiny program against the *installed* package, the way a user of Tilecast would:
# install this build tree into a fresh prefix, configure tests/consumer/project with only that
# prefix on CMAKE_PREFIX_PATH, build it, run it. It needs the whole tree built first, which is
# how CTest is run after `cmake --build`. The program also loads a DICOM series that
# tilecast_write_series (GDCM, in this tree) writes for it.
add_executable(tilecast_write_series write_series.cpp)
target_link_libraries(tilecast_write_series PRIVATE tilecast_flags gdcmMSFF)
target_include_directories(tilecast_write_series PRIVATE ${PROJECT_SOURCE_DIR}/engine/include)
add_test(NAME consumer.find_package
  COMMAND ${CMAKE_COMMAND}
    "-DTILECAST_BINARY_DIR=${PROJECT_BINARY_DIR}"
    "-DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project"
    "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work"
    "-DCONFIG=$<CONFIG>"
    "-DGENERATOR=${CMAKE_GENERATOR}"
    "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
    "-DCXX_COMPILER=${CMAKE_CXX_COMPILER}"
    "-DSANITIZE=${TILECAST_SANITIZE}"
    "-DSERIES_WRITER=$<TARGET_FILE:tilecast_write_series>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(consumer.find_package PROPERTIES TIMEOUT 300)
tilecast_sanitizer_environment()
