# Fuzz targets (fuzz_X.cpp, each a libFuzzer entry point asserting its parser's invariants).
# Default: each target with tests/fuzz/driver.cpp (deterministic random and mutated inputs)
# as a ctest test (label fuzz), so GCC and the sanitizer build run them; the driver first
# replays every file of corpus/X (libFuzzer's minimised corpus, committed) and of
# regressions/X (each crash libFuzzer found, committed with its fix).
# -DSAIL_FUZZ=ON with clang (the top-level CMakeLists then configures only the libraries
# the targets link, instrumented): real libFuzzer binaries, built by the target `fuzz` and
# run by `tools/sail fuzz`.
set(SAIL_FUZZ_ITERATIONS 20000 CACHE STRING "Inputs per fuzz target in ctest")

set(dbc_seeds ${CMAKE_SOURCE_DIR}/dbc/toyota_rav4_tss2.dbc)
foreach(f cantools/multiplex_2.dbc cantools/issue_184_extended_mux_cascaded.dbc cantools/floating_point.dbc
          cantools/cp1252.dbc cantools/fd_test.dbc opendbc/_toyota_2017.dbc)
  if(EXISTS ${SAIL_SHARED_DIR}/data/dbc/${f})
    list(APPEND dbc_seeds ${SAIL_SHARED_DIR}/data/dbc/${f})
  endif()
endforeach()
set(candump_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/sample.log)
set(libpanda_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/sample.csv)
set(asc_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/sample.asc)
set(blf_seeds)  # corpus/blf: files our writer and python-can's (stored containers) wrote
set(cannelloni_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds/cannelloni.bin)
file(GLOB scenario_seeds ${CMAKE_SOURCE_DIR}/vehicle_model/scenarios/*.json)
file(GLOB firmware_config_seeds ${CMAKE_SOURCE_DIR}/firmware/configs/*.json)

# target -> the libraries it links
set(fuzz_libs_dbc sail_can)
set(fuzz_libs_candump sail_can)
set(fuzz_libs_libpanda sail_can)
set(fuzz_libs_asc sail_can)
set(fuzz_libs_blf sail_can)
set(fuzz_libs_cannelloni sail_can)
set(fuzz_libs_nmea sail_firmware_core)
set(fuzz_libs_vsl_snapshot sail_firmware_core)
set(fuzz_libs_firmware_config sail_firmware_core)
set(fuzz_libs_firmware_core sail_firmware_core)
set(fuzz_libs_scenario sail_vehicle_model)
set(fuzz_libs_postings sail_vsl)
set(fuzz_libs_vsl_query sail_vsl)

if(SAIL_FUZZ)
  add_custom_target(fuzz)
endif()
foreach(target dbc candump libpanda asc blf cannelloni nmea vsl_snapshot firmware_config firmware_core scenario postings vsl_query)
  set(name fuzz_${target})
  if(SAIL_FUZZ)
    add_executable(${name} ${name}.cpp)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(fuzz ${name})
  else()
    add_executable(${name} ${name}.cpp driver.cpp)
    set(iterations ${SAIL_FUZZ_ITERATIONS})
    if(target STREQUAL "firmware_core")
      # Each input is up to 3,000 control steps of the whole controller.
      set(iterations 2000)
    endif()
    if(SAIL_SANITIZE AND target MATCHES "^(candump|libpanda|asc|blf|firmware_core)$")
      # A log input opens four readers with 1 MiB buffers; under ASan every one is an mmap
      # and a quarantine, so the sanitizer tree runs the first tenth of the same inputs.
      math(EXPR iterations "${iterations} / 10")
    endif()
    add_test(NAME ${name} COMMAND ${name} ${iterations} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target}
             ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} ${${target}_seeds})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600)
  endif()
  if(SAIL_FUZZ AND target STREQUAL "scenario")
    # The scenario parser alone (it needs nothing else of the plant): the fuzz tree then
    # compiles one file of sail_vehicle_model instead of all of them.
    target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/vehicle_model/src/scenario.cpp)
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/vehicle_model/include)
    target_compile_definitions(${name} PRIVATE SAIL_VEHICLE_MODEL_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/vehicle_model/scenarios")
    target_link_libraries(${name} PRIVATE sail_text nlohmann_json::nlohmann_json)
  else()
    target_link_libraries(${name} PRIVATE ${fuzz_libs_${target}})
  endif()
  target_compile_definitions(${name} PRIVATE SAIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
