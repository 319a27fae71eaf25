# The bench's analysis and report library: synthetic series with known answers, CSV round
# trips, report.json determinism, report.html structure, the CI bands and their file.
sail_test_binary(sail_bench_tests LIBS sail_bench nlohmann_json::nlohmann_json)
# The Chromium render check decodes the screenshot to look at its pixels when libpng is
# there; without it, it falls back to the PNG's size.
find_package(PNG QUIET)
if(PNG_FOUND)
  target_link_libraries(sail_bench_tests PRIVATE PNG::PNG)
  target_compile_definitions(sail_bench_tests PRIVATE SAIL_HAVE_PNG=1)
endif()
