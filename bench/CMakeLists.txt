# The closed-loop bench: its pure analysis and reports (time series CSV, rise/fall events,
# variability, safety, compliance, report.json/report.html, CI bands) and the lockstep
# runner. Sources are globbed so a new part of the bench needs no CMake edit here.
file(GLOB SAIL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sail_bench ${SAIL_BENCH_SOURCES})
target_include_directories(sail_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE src)
target_compile_features(sail_bench PUBLIC cxx_std_20)
target_link_libraries(sail_bench PUBLIC sail_can nlohmann_json::nlohmann_json)

# Lockstep mode (lockstep.cpp): the plant, the firmware core and the VSL feed's core in
# one process.
target_link_libraries(sail_bench PUBLIC sail_vehicle_model sail_firmware_core sail_vsl)
