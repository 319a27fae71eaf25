# sail-can: the command line in main.cpp, each subcommand in its own file, the helpers
# they share in common.cpp (declared with the subcommands' arguments in sail_can.hpp).
add_executable(sail-can
  main.cpp
  common.cpp
  decode.cpp
  convert.cpp
  info.cpp
  dump.cpp
  check.cpp
  record.cpp
  replay.cpp
  send.cpp
  gen.cpp
  monitor.cpp
  plot.cpp
)
target_link_libraries(sail-can PRIVATE sail_can sail_cli sail_text CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(sail-can PRIVATE SAIL_VERSION="${PROJECT_VERSION}")
install(TARGETS sail-can RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT firmware)
