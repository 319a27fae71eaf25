# The firmware's functional core (sail_firmware_core): gps2vsl, posted speed, the VSL
# snapshot parser, lead selection, the pure control stages (setpoint mux, ramp, P
# controller, CBF safety filter, acceleration limits, libpanda engagement rules) and the
# whole controller as one I/O-free object (Firmware). No I/O: the standard library,
# sail_can's codec, nlohmann-json and the compiled-in DBCs and corridor table only, so it
# stays small for the Pi and the bench can step it in lockstep.
file(GLOB SAIL_FIRMWARE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The corridor table is data, not plant code: compiled in like the project DBC.
set(SAIL_FIRMWARE_CORRIDOR ${CMAKE_SOURCE_DIR}/vehicle_model/data/i24_corridor.json)
sail_embed_text(generated_corridor ${SAIL_FIRMWARE_CORRIDOR} sail::fw i24_corridor_text)

add_library(sail_firmware_core ${SAIL_FIRMWARE_CORE_SOURCES} ${generated_corridor})
target_include_directories(sail_firmware_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_compile_features(sail_firmware_core PUBLIC cxx_std_20)
target_link_libraries(sail_firmware_core PUBLIC sail_can nlohmann_json::nlohmann_json PRIVATE sail_project_dbc sail_firmware_dbc)

# The shell (sail_firmware): CAN buses, the GPS reader, the VSL client (libcurl on its
# own thread), telemetry sinks and the real-time loop around the core.
find_package(CURL REQUIRED)
file(GLOB SAIL_FIRMWARE_SHELL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/shell/*.cpp)
if(SAIL_FIRMWARE_SHELL_SOURCES)
  add_library(sail_firmware ${SAIL_FIRMWARE_SHELL_SOURCES})
  target_include_directories(sail_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
  target_link_libraries(sail_firmware PUBLIC sail_firmware_core sail_can Threads::Threads PRIVATE CURL::libcurl)
endif()
