# The VSL feed's tests: the pure core (label unit) and the real server over HTTP with
# libcurl, in process and as a child process (label integration).
file(GLOB SAIL_VSL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sail_vsl_tests ${SAIL_VSL_TEST_SOURCES})
target_link_libraries(sail_vsl_tests PRIVATE sail_vsl nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(sail_vsl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(sail_vsl_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
include(GoogleTest)
# Core tests are named VslCore* (label unit); the rest talk SQLite or HTTP (label
# integration). CMake 3.25 cannot filter discovery, so a ctest include file, run after the
# discovered list, relabels by name.
gtest_discover_tests(sail_vsl_tests TEST_LIST SAIL_VSL_TESTS DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/label_unit.cmake)
