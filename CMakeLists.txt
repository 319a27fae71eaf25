cmake_minimum_required(VERSION 3.25)
project(sail_bench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SAIL_WERROR "Treat warnings as errors" OFF)
option(SAIL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SAIL_BENCHMARKS "Build the Google Benchmark programs" ON)

add_compile_options(-Wall -Wextra)
if(SAIL_WERROR)
  add_compile_options(-Werror)
endif()
if(SAIL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment (__SANITIZE_ADDRESS__) and
  # offsets its blocks by hand, while Debian's libceres was built trusting it: an Eigen
  # function our code instantiates then interposes the library's, which frees a block it did
  # not offset (ASan's bad-free in Ceres' covariance). glibc's and ASan's malloc both align
  # to 16 bytes, all Eigen asks for without AVX, so keep the library's choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Every program lands in build/bin (or <builddir>/bin for other trees).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Where tests find the third-party reference data; tests skip when it is absent.
set(SAIL_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Reference data folder (../shared)")

include(cmake/sail_embed_text.cmake)

find_package(Threads REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)

add_subdirectory(can)
add_subdirectory(dbc)
add_subdirectory(vehicle_model)
add_subdirectory(firmware_shim)
add_subdirectory(calibration)
# Parts above the libraries (each folder is added when it exists, so parts land one by one):
# vsl/ the VSL feed's store and snapshot builder; bench/ the closed-loop bench and its
# analysis and reports.
foreach(part vsl bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
