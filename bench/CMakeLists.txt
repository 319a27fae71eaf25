# The closed-loop bench: its pure analysis and reports (time series CSV, rise/fall events,
# variability, safety, compliance, report.json/report.html, CI bands) and the lockstep
# runner.
add_library(sail_bench
  src/analysis.cpp
  src/bands.cpp
  src/faults.cpp
  src/from_log.cpp
  src/heap.cpp
  src/html.cpp
  src/lockstep.cpp
  src/processes.cpp
  src/replay.cpp
  src/report.cpp
  src/sweep.cpp
  src/timeseries.cpp)
target_include_directories(sail_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_compile_features(sail_bench PUBLIC cxx_std_20)
target_link_libraries(sail_bench PUBLIC sail_can nlohmann_json::nlohmann_json PRIVATE sail_text)

# Lockstep mode (lockstep.cpp): the plant, the firmware core and the VSL feed's core in
# one process.
target_link_libraries(sail_bench PUBLIC sail_vehicle_model sail_firmware_core sail_vsl)

install(FILES bands.json bands_paper_deployment.json DESTINATION ${SAIL_INSTALL_DATADIR}/bands)
install(DIRECTORY sweeps/ DESTINATION ${SAIL_INSTALL_DATADIR}/sweeps FILES_MATCHING PATTERN "*.json")
