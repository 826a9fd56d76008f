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
  diff_command.cpp)
set_target_properties(tilecast_cli PROPERTIES OUTPUT_NAME tilecast)
target_link_libraries(tilecast_cli PRIVATE tilecast::engine tilecast::transport CLI11::CLI11
  nlohmann_json::nlohmann_json PkgConfig::OIIO tilecast_flags)
install(TARGETS tilecast_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
