add_executable(sail-plant main.cpp)
# libcurl: --vsl-url posts the traffic operations' postings to sail-vsl (the program only;
# the vehicle_model library stays free of I/O).
find_package(CURL REQUIRED)
target_link_libraries(sail-plant PRIVATE sail_vehicle_model sail_text sail_cli CLI11::CLI11 CURL::libcurl Threads::Threads)
target_compile_definitions(sail-plant PRIVATE SAIL_VERSION="${PROJECT_VERSION}")
install(TARGETS sail-plant RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
