add_executable(sail-calibrate main.cpp report_html.cpp)
target_link_libraries(sail-calibrate PRIVATE sail_calibration sail_cli CLI11::CLI11)
target_compile_definitions(sail-calibrate PRIVATE SAIL_VERSION="${PROJECT_VERSION}")
install(TARGETS sail-calibrate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
