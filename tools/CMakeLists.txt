add_executable(sail-can sail-can/main.cpp)
target_link_libraries(sail-can PRIVATE sail_can CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(sail-can PRIVATE SAIL_VERSION="${PROJECT_VERSION}")

add_executable(sail-plant sail-plant/main.cpp)
# libcurl: --vsl-url posts the traffic operations' postings to sail-vsl (the program only;
# the vehicle_model library stays free of I/O).
find_package(CURL REQUIRED)
target_link_libraries(sail-plant PRIVATE sail_vehicle_model CLI11::CLI11 CURL::libcurl Threads::Threads)
target_compile_definitions(sail-plant PRIVATE SAIL_VERSION="${PROJECT_VERSION}")

# The other programs each bring their own CMakeLists.txt in their folder.
foreach(tool sail-firmware sail-vsl sail-bench sail-calibrate)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
