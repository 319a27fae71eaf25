# The CAN kit: frames, the DBC parser and codec (against cantools' and opendbc's files in
# ../shared, and the project's own DBC), checksums and counters, the log formats, the
# buses (SocketCAN skips here and runs in tests/qemu), the clocks.
sail_test_binary(sail_can_tests LIBS sail_can sail_project_dbc nlohmann_json::nlohmann_json
  TSAN_SOURCES test_clock.cpp test_bus_sim.cpp test_log_common.cpp)
