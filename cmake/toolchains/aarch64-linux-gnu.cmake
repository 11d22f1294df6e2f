# arm64 (aarch64) Linux with Debian's cross compilers (g++-aarch64-linux-gnu) against a sysroot of
# Debian's arm64 packages unpacked by scripts/cross-arm64 (docs/cross-arm64.md); the test binaries
# run under qemu-user. The sysroot: -DFORESIGHT_ARM64_SYSROOT=DIR, else the environment variable
# FORESIGHT_ARM64_SYSROOT, else build/arm64-sysroot of this source tree.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# The sysroot, also handed to try_compile's projects (they re-read this file without the cache).
if(NOT FORESIGHT_ARM64_SYSROOT)
  if(DEFINED ENV{FORESIGHT_ARM64_SYSROOT})
    set(FORESIGHT_ARM64_SYSROOT "$ENV{FORESIGHT_ARM64_SYSROOT}")
  else()
    get_filename_component(FORESIGHT_ARM64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../../build/arm64-sysroot" ABSOLUTE)
  endif()
endif()
set(FORESIGHT_ARM64_SYSROOT "${FORESIGHT_ARM64_SYSROOT}" CACHE PATH "arm64 sysroot (scripts/cross-arm64)")
if(NOT EXISTS "${FORESIGHT_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu")
  message(FATAL_ERROR "no arm64 sysroot at ${FORESIGHT_ARM64_SYSROOT}: run scripts/cross-arm64 (or set FORESIGHT_ARM64_SYSROOT)")
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES FORESIGHT_ARM64_SYSROOT)

# --sysroot: the compiler keeps its own libc and libstdc++ (/usr/aarch64-linux-gnu) and searches
# the sysroot's usr/include[/aarch64-linux-gnu] and [usr/]lib/aarch64-linux-gnu after them.
set(CMAKE_SYSROOT "${FORESIGHT_ARM64_SYSROOT}")
# The shared libraries' own dependencies (OpenCV -> GDAL -> ...) resolved inside the sysroot.
set(_arm64_libs "${FORESIGHT_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu:${FORESIGHT_ARM64_SYSROOT}/lib/aarch64-linux-gnu")
foreach(_kind EXE SHARED MODULE)
  set(CMAKE_${_kind}_LINKER_FLAGS_INIT "-Wl,-rpath-link,${_arm64_libs}")
endforeach()

# Headers, libraries and CMake packages from the sysroot only; programs (protoc, python) from the host.
set(CMAKE_FIND_ROOT_PATH "${FORESIGHT_ARM64_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${FORESIGHT_ARM64_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR} "${FORESIGHT_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${FORESIGHT_ARM64_SYSROOT}/usr/share/pkgconfig")

# ctest and gtest_discover_tests run the arm64 binaries under qemu-user: -L makes the sysroot the
# guest's /, so its /lib/ld-linux-aarch64.so.1 loads the sysroot's libraries (libc6:arm64 included).
find_program(FORESIGHT_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${FORESIGHT_QEMU_AARCH64};-L;${FORESIGHT_ARM64_SYSROOT}")
