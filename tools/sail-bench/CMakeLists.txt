add_executable(sail-bench main.cpp)
target_link_libraries(sail-bench PRIVATE sail_bench sail_text sail_cli CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(sail-bench PRIVATE SAIL_VERSION="${PROJECT_VERSION}"
  SAIL_BANDS_FILE="${CMAKE_SOURCE_DIR}/bench/bands.json"
  SAIL_FAULT_MATRIX_FILE="${CMAKE_SOURCE_DIR}/bench/faults/matrix.json")
install(TARGETS sail-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
