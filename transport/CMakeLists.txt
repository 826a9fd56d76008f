# tilecast::transport: the tile wire format, the ZeroMQ publisher and render server, the subscriber.
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(cppzmq REQUIRED)

add_library(tilecast_transport SHARED
  src/curve.cpp
  src/endpoints.cpp
  src/packet.cpp
  src/progressive_image.cpp
  src/publisher.cpp
  src/server.cpp
  src/subscriber.cpp
  src/viewer_requests.cpp
  src/zap.cpp)
add_library(tilecast::transport ALIAS tilecast_transport)
set_target_properties(tilecast_transport PROPERTIES
  OUTPUT_NAME tilecast_transport
  EXPORT_NAME transport
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(tilecast_transport PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tilecast_transport
  PUBLIC tilecast_engine
  PRIVATE $<BUILD_INTERFACE:tilecast_flags> cppzmq PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::DEFLATE
          nlohmann_json::nlohmann_json Threads::Threads)

install(TARGETS tilecast_transport EXPORT tilecastTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tilecast DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
