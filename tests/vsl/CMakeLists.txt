# The VSL feed's tests (sail_vsl_tests): the pure core (VslCore*, label unit) and the
# store, the real server over HTTP with libcurl in process, and the sail-vsl program as a
# child process (label integration).
find_package(CURL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
file(GLOB SAIL_VSL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sail_vsl_tests ${SAIL_VSL_TEST_SOURCES})
target_link_libraries(sail_vsl_tests PRIVATE sail_vsl sail_vsl_store sail_vsl_server CURL::libcurl SQLite::SQLite3 ZLIB::ZLIB
  nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main Threads::Threads)
target_include_directories(sail_vsl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(sail_vsl_tests PRIVATE
  SAIL_SHARED_DIR="${SAIL_SHARED_DIR}"
  SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SAIL_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(sail_vsl_tests sail-vsl)
include(GoogleTest)
# CMake 3.25 cannot filter discovery and LABELS given here would be appended to, so a
# ctest include file, run after the discovered list, labels each test by its name.
gtest_discover_tests(sail_vsl_tests TEST_LIST SAIL_VSL_TESTS DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/label_unit.cmake)
