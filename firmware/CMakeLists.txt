# The firmware's functional core (sail_firmware_core): gps2vsl, posted speed, the VSL
# snapshot parser, lead selection, the pure control stages (setpoint mux, ramp, P
# controller, CBF safety filter, acceleration limits, libpanda engagement rules) and the
# whole controller as one I/O-free object (Firmware). No I/O: the standard library,
# sail_can's codec, sail_corridor (the corridor table, compiled in), nlohmann-json and the
# compiled-in DBCs only, so it stays small for the Pi and the bench can step it in lockstep.

add_library(sail_firmware_core
  src/accel_limits.cpp
  src/cbf_filter.cpp
  src/control_chain.cpp
  src/corridor.cpp
  src/emergency_brake.cpp
  src/engagement.cpp
  src/firmware.cpp
  src/firmware_config.cpp
  src/gps2vsl.cpp
  src/lead.cpp
  src/nmea.cpp
  src/nominal_p.cpp
  src/posted_speed.cpp
  src/ramp.cpp
  src/setpoint_mux.cpp
  src/vsl_record.cpp
  src/vsl_snapshot.cpp)
target_include_directories(sail_firmware_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_compile_features(sail_firmware_core PUBLIC cxx_std_20)
target_link_libraries(sail_firmware_core PUBLIC sail_can sail_corridor nlohmann_json::nlohmann_json PRIVATE sail_project_dbc sail_firmware_dbc sail_text)

# The shell (sail_firmware): CAN buses, the GPS reader (libgps for gpsd://), the VSL
# client (libcurl on its own thread), telemetry sinks and the real-time loop around the core.
find_package(CURL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPS REQUIRED IMPORTED_TARGET libgps)
add_library(sail_firmware
  src/shell/gps_reader.cpp
  src/shell/run.cpp
  src/shell/telemetry_sink.cpp
  src/shell/vsl_client.cpp)
target_include_directories(sail_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_link_libraries(sail_firmware PUBLIC sail_firmware_core sail_can Threads::Threads PRIVATE CURL::libcurl PkgConfig::GPS sail_text)

install(DIRECTORY configs/ DESTINATION ${SAIL_INSTALL_DATADIR}/firmware FILES_MATCHING PATTERN "*.json")
