# Warnings, determinism and sanitizer flags shared by every Foresight target.
add_library(foresight_compile_options INTERFACE)
add_library(foresight::compile_options ALIAS foresight_compile_options)
target_compile_options(foresight_compile_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  # Bit-identical results across builds: no fused multiply-add contraction.
  -ffp-contract=off)
if(FORESIGHT_WERROR)
  target_compile_options(foresight_compile_options INTERFACE -Werror)
endif()
if(FORESIGHT_SANITIZE)
  add_compile_options(-fsanitize=${FORESIGHT_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FORESIGHT_SANITIZE})
  # malloc is the sanitizer's (ASan's and TSan's ignore mallopt and count memory themselves);
  # one definition for GCC and clang, which name their sanitizer macros differently.
  if(FORESIGHT_SANITIZE MATCHES "address|thread")
    add_compile_definitions(FORESIGHT_SANITIZER_ALLOCATOR=1)
  endif()
endif()
# libFuzzer targets (tests/fuzz): clang only; every target gets coverage instrumentation for the
# fuzzer, the fuzz executables link libFuzzer itself (-fsanitize=fuzzer, tests/fuzz/CMakeLists.txt).
if(FORESIGHT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FORESIGHT_FUZZ needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}: use `cmake --preset fuzz`")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
