add_library(sail_can
  src/frame.cpp
  src/dbc_parser.cpp
  src/dbc_combine.cpp
  src/codec.cpp
  src/checksum.cpp
  src/integrity.cpp
  src/log_candump.cpp
  src/log_libpanda.cpp
  src/log_asc.cpp
  src/log_blf.cpp
  src/log_csv.cpp
  src/log.cpp
  src/line_reader.cpp
  src/clock.cpp
  src/bus.cpp
  src/bus_sim.cpp
  src/bus_udp.cpp
  src/bus_socketcan.cpp
  src/monitor.cpp
  src/plot.cpp
  src/signal_pattern.cpp
)
target_include_directories(sail_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_link_libraries(sail_can PUBLIC Threads::Threads PRIVATE sail_text)
# BLF's containers are zlib-compressed (Debian zlib1g-dev).
find_package(ZLIB REQUIRED)
target_link_libraries(sail_can PRIVATE ZLIB::ZLIB)
