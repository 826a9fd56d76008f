# A user's project: it knows Tilecast only through find_package and the installed headers.
cmake_minimum_required(VERSION 3.25)
project(tilecast_consumer LANGUAGES CXX)

find_package(tilecast REQUIRED)

add_executable(tilecast_consumer main.cpp)
# engine_tbb brings oneTBB (found by tilecast's package config) for the service-arena entry point.
target_link_libraries(tilecast_consumer PRIVATE tilecast::engine_tbb tilecast::transport)
