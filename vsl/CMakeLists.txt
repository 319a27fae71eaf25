# The VSL feed, in three layers so each user links only what it needs:
#   sail_vsl         the pure core: gantries, postings, the snapshot builder and its JSON
#                    (no I/O, no clock; the lockstep bench links only this)
#   sail_vsl_store   the SQLite store (WAL, schema migrations, imports/exports)
#   sail_vsl_server  the HTTP feed (cpp-httplib) on top of the store
add_library(sail_vsl src/snapshot.cpp src/time.cpp src/postings.cpp)
target_include_directories(sail_vsl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_link_libraries(sail_vsl PUBLIC sail_corridor PRIVATE sail_text nlohmann_json::nlohmann_json)
target_compile_features(sail_vsl PUBLIC cxx_std_20)

# The store and the server run on the bench PC only.
if(SAIL_HOST_PARTS)
  find_package(SQLite3 REQUIRED)
  add_library(sail_vsl_store src/store.cpp)
  target_link_libraries(sail_vsl_store PUBLIC sail_vsl PRIVATE SQLite::SQLite3)

  # cpp-httplib from Debian: a declarations-only header and libcpp-httplib.so built with
  # OpenSSL, zlib and brotli support; pkg-config gives the matching -D flags.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
  find_package(ZLIB REQUIRED)
  add_library(sail_vsl_server src/server.cpp)
  # One file: nothing for a unity file to share, and GCC takes a .cpp included by one for a
  # header (its Impl, with members of anonymous-namespace types, trips -Wsubobject-linkage).
  set_target_properties(sail_vsl_server PROPERTIES UNITY_BUILD OFF)
  target_link_libraries(sail_vsl_server PUBLIC sail_vsl_store PRIVATE sail_text PkgConfig::CPPHTTPLIB ZLIB::ZLIB Threads::Threads)
endif()
