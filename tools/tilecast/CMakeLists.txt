add_executable(tilecast_cli
  main.cpp
  cli_common.cpp
  cli_parameters.cpp
  params_command.cpp
  render_command.cpp
  info_command.cpp
  dvh_command.cpp
  dvh_plot.cpp
  volume_commands.cpp
  simulate_command.cpp
  serve_command.cpp
  view_command.cpp
  demo_command.cpp
  annotate.cpp
  diff_command.cpp)
set_target_properties(tilecast_cli PROPERTIES OUTPUT_NAME tilecast)
target_link_libraries(tilecast_cli PRIVATE tilecast::engine tilecast::transport tilecast_viewer_net CLI11::CLI11
  nlohmann_json::nlohmann_json PkgConfig::OIIO tilecast_flags)
if(TILECAST_BUILD_VIEWER)
  target_link_libraries(tilecast_cli PRIVATE tilecast_viewer_ui)
endif()
install(TARGETS tilecast_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
