# Cross build for a Raspberry Pi 4 (aarch64, Debian / Raspberry Pi OS bookworm) from a
# Debian x86-64 machine: Debian's cross compilers (crossbuild-essential-arm64) and the arm64
# multiarch -dev packages (dpkg --add-architecture arm64), which install their libraries in
# /usr/lib/aarch64-linux-gnu beside the host's. tools/sail pi-build installs both.
#
#   cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
#
# ctest runs the aarch64 test binaries through qemu-aarch64 user emulation (Debian
# qemu-user): binfmt_misc is not assumed, so the emulator is named here and CMake puts it
# in front of every test command and of GoogleTest's discovery run.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# Multiarch: find_library and the packages' CMake configs look in lib/aarch64-linux-gnu.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# pkg-config: the arm64 .pc files only (cpp-httplib's, for the firmware's tests).
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
# The programs of the host (compilers, python3, qemu) run; the libraries are the arm64 ones.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
# The arm64 dynamic loader and libraries are where the multiarch packages put them, so the
# emulator needs no prefix (-L): the binaries run as they would on the Pi.
find_program(SAIL_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR ${SAIL_QEMU_AARCH64})
