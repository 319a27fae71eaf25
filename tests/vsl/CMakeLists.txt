# The VSL feed: the pure core (VslCore*, label unit) and the store, the real server over
# HTTP with libcurl in process, and the sail-vsl program as a child process
# (VslIntegration*).
find_package(CURL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
sail_test_binary(sail_vsl_tests
  LIBS sail_vsl sail_vsl_store sail_vsl_server CURL::libcurl SQLite::SQLite3 ZLIB::ZLIB nlohmann_json::nlohmann_json Threads::Threads
  DEPENDS sail-vsl
  TSAN_SOURCES test_server.cpp test_cli.cpp TSAN_DEPENDS sail-vsl
  PROPERTIES TIMEOUT 120)
