# The firmware's tests (sail_firmware_tests): the pure core and the Firmware object
# (label unit), the shell against a real HTTP server, buses and the built program
# (label integration: test names FwIntegration*). The vehicle model is linked here only,
# to check the firmware reads the plant's NMEA; the firmware itself never links it.
file(GLOB SAIL_FIRMWARE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sail_firmware_tests ${SAIL_FIRMWARE_TEST_SOURCES})
sail_test_pch(sail_firmware_tests)
set(sail_firmware_test_libs sail_firmware_core sail_vehicle_model nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
if(TARGET sail_firmware)
  list(APPEND sail_firmware_test_libs sail_firmware)
  target_compile_definitions(sail_firmware_tests PRIVATE SAIL_HAVE_FIRMWARE_SHELL=1)
endif()
# cpp-httplib from Debian: a declarations-only header and libcpp-httplib.so (the local
# VSL server of the integration tests; the firmware itself talks HTTP through libcurl).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SAIL_FW_TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
list(APPEND sail_firmware_test_libs PkgConfig::SAIL_FW_TEST_HTTPLIB)
target_link_libraries(sail_firmware_tests PRIVATE ${sail_firmware_test_libs})
target_include_directories(sail_firmware_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(sail_firmware_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
if(TARGET sail-firmware)
  add_dependencies(sail_firmware_tests sail-firmware)
endif()
include(GoogleTest)
# CMake 3.25 cannot filter discovery, so a ctest include file run after the discovered
# list labels by name: FwIntegration* integration, the rest unit.
gtest_discover_tests(sail_firmware_tests TEST_LIST SAIL_FIRMWARE_TESTS DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/labels.cmake)
