# The firmware: the pure stages and the I/O-free Firmware object (label unit), and the
# shell against a real HTTP server, buses and the built program (suites FwIntegration*).
# The vehicle model is linked here only, to check the firmware reads the plant's NMEA; the
# firmware itself never links it. cpp-httplib from Debian is the local VSL server of the
# shell's tests (the firmware talks HTTP through libcurl).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SAIL_FW_TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
sail_test_binary(sail_firmware_tests
  LIBS sail_firmware_core sail_firmware sail_vehicle_model nlohmann_json::nlohmann_json PkgConfig::SAIL_FW_TEST_HTTPLIB
  DEPENDS sail-firmware
  TSAN_SOURCES test_integration.cpp test_program.cpp TSAN_DEPENDS sail-firmware
  PROPERTIES TIMEOUT 120)
