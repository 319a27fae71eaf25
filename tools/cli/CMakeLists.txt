# sail_cli: what the programs' mains share (the stop-on-signal flag, the command-line
# parse and the exit codes of what the work throws, the checks of numeric options, the
# progress line on a terminal). For the mains only: no library links it.
add_library(sail_cli src/signals.cpp src/exit.cpp src/numbers.cpp src/progress.cpp)
target_include_directories(sail_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(sail_cli PUBLIC cxx_std_20)
target_link_libraries(sail_cli PUBLIC CLI11::CLI11)
