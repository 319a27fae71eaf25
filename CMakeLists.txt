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
option(SAIL_TSAN "Build with ThreadSanitizer (ctest -L tsan runs the tests that start threads)" OFF)
option(SAIL_BENCHMARKS "Build the Google Benchmark programs" ON)
# The Pi runs the firmware and sail-can only. A cross build (cmake/toolchains/) leaves out
# what only the bench PC runs: the fits (Ceres), the VSL feed's store and server (SQLite,
# cpp-httplib), their programs, sail-plant, the fuzz and qemu tests.
if(CMAKE_CROSSCOMPILING)
  set(sail_host_parts_default OFF)
else()
  set(sail_host_parts_default ON)
endif()
option(SAIL_HOST_PARTS "Build the bench PC's parts (fits, VSL store and server, their programs)" ${sail_host_parts_default})

add_compile_options(-Wall -Wextra)
# No fused multiply-add where the source has a multiply and an add: GCC contracts them by
# default in C++ (-ffp-contract=fast) wherever the target has FMA, which aarch64 always
# has and baseline x86-64 has not, so the Pi's firmware would round differently from the
# bench's (seen: the codec's exact check of raw * factor + offset against its reference
# failed on aarch64). Off, both builds compute the same bits.
add_compile_options(-ffp-contract=off)
if(SAIL_WERROR)
  add_compile_options(-Werror)
endif()
# -DSAIL_FUZZ=ON (clang): the fuzz targets as libFuzzer binaries (tests/fuzz, `tools/sail
# fuzz`), in a tree that configures only the libraries they link, every one instrumented so
# coverage reaches into them.
option(SAIL_FUZZ "Build the fuzz targets as libFuzzer binaries (clang) and only what they link" OFF)
if(SAIL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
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
if(SAIL_TSAN)
  if(SAIL_SANITIZE)
    message(FATAL_ERROR "SAIL_TSAN and SAIL_SANITIZE cannot be combined (TSan and ASan each own the address space)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# mold links the native trees when it is installed (tools/debian-packages.txt; GCC 12 and
# clang take -fuse-ld=mold): the test binaries and programs are large under the
# sanitizers, and GNU ld is several times slower on them. Not the cross build: Debian's
# aarch64 GCC looks for an aarch64-linux-gnu-ld.mold, which the mold package does not ship.
# -DSAIL_MOLD=OFF links with the toolchain's default linker.
find_program(SAIL_MOLD_PROGRAM ld.mold)
option(SAIL_MOLD "Link with mold when it is installed (native builds)" ON)
if(SAIL_MOLD AND SAIL_MOLD_PROGRAM AND NOT CMAKE_CROSSCOMPILING)
  add_link_options(-fuse-ld=mold)
endif()

# Unity builds (CMake's UNITY_BUILD): each target's files are compiled eight at a time as
# one file, so the templates they share (nlohmann/json's parser and serializer, the
# standard library's containers and strings, Eigen's) are instantiated and compiled once
# per eight files instead of once per file. The files of one target therefore must not
# define the same name in their anonymous namespaces. -DSAIL_UNITY=OFF compiles file by
# file (what an editor's tooling sees anyway, through compile_commands.json).
option(SAIL_UNITY "Compile each target's files as unity files of eight" ON)
if(SAIL_UNITY)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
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

# Where `cmake --install` puts things: programs in bin/, the data their users read (DBCs,
# the corridor table, scenarios, params, bands, firmware configs) in share/sail/.
include(GNUInstallDirs)
set(SAIL_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/sail)

# The parts, each below the ones it uses: dependencies only run downwards.
add_subdirectory(text)           # sail_text: JSON strings, short figures, bounded reads, JSON with limits
add_subdirectory(can)            # sail_can: the CAN kit
add_subdirectory(dbc)            # the DBCs the bench ships, compiled in
add_subdirectory(corridor)       # sail_corridor: the I-24 corridor table and its parser
add_subdirectory(vehicle_model)  # sail_vehicle_model: the plant
add_subdirectory(firmware)       # sail_firmware_core and its shell sail_firmware
if(SAIL_HOST_PARTS AND NOT SAIL_FUZZ)
  add_subdirectory(calibration)  # sail_calibration: the plant and controller fits
endif()
add_subdirectory(vsl)            # sail_vsl, sail_vsl_store, sail_vsl_server: the VSL feed
if(SAIL_FUZZ)  # the fuzz targets and nothing else (cmake --build build-fuzz --target fuzz)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(bench)          # sail_bench: the closed-loop bench
add_subdirectory(tools)          # the programs
add_subdirectory(firmware/packaging)  # the Pi's Debian package (cpack -G DEB)

enable_testing()
add_subdirectory(tests)
