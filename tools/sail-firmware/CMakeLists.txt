# sail-firmware: the production controller's program (the shell around the pure core).
# It links neither the plant, SQLite nor Ceres (tests/firmware checks its ldd).
add_executable(sail-firmware main.cpp)
target_link_libraries(sail-firmware PRIVATE sail_firmware sail_cli sail_text CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(sail-firmware PRIVATE SAIL_VERSION="${PROJECT_VERSION}")
install(TARGETS sail-firmware RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT firmware)
