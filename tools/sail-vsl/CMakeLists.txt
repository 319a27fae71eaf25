add_executable(sail-vsl main.cpp)
target_link_libraries(sail-vsl PRIVATE sail_vsl_server sail_vsl_store sail_vsl sail_cli CLI11::CLI11 PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json)
target_compile_definitions(sail-vsl PRIVATE SAIL_VERSION="${PROJECT_VERSION}"
  SAIL_VSL_CORRIDOR="${CMAKE_SOURCE_DIR}/corridor/data/i24_corridor.json")
install(TARGETS sail-vsl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
