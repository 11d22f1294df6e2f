# libFuzzer targets, one per parser or decoder (FORESIGHT_FUZZ=ON; `cmake --preset fuzz`,
# scripts/fuzz). Clang only: every library is compiled with -fsanitize=fuzzer-no-link plus
# FORESIGHT_SANITIZE (cmake/ForesightCompileOptions.cmake); the targets link libFuzzer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FORESIGHT_FUZZ needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}: use `cmake --preset fuzz`")
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/targets.cmake)
# The helpers every body uses.
add_library(foresight_fuzz_support STATIC fuzz_support.cpp)
target_compile_definitions(foresight_fuzz_support PRIVATE ${FORESIGHT_FUZZ_DEFINITIONS})
target_link_libraries(foresight_fuzz_support PRIVATE foresight::compile_options)

# One executable per target: its body and libFuzzer's entry point calling it.
foreach(_fuzz ${FORESIGHT_FUZZ_TARGETS})
  add_executable(${_fuzz} libfuzzer_main.cpp ${_fuzz}.cpp)
  target_compile_definitions(${_fuzz} PRIVATE FORESIGHT_FUZZ_BODY=${FORESIGHT_FUZZ_BODY_${_fuzz}})
  target_link_libraries(${_fuzz} PRIVATE foresight_fuzz_support ${FORESIGHT_FUZZ_LIBS_${_fuzz}} foresight::compile_options)
  target_link_options(${_fuzz} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${FORESIGHT_FUZZ_TARGETS})

# The generators of the MCAP and the rendered perception seeds (run by hand; their output is committed).
add_executable(fuzz_make_mcap_seeds make_mcap_seeds.cpp)
target_link_libraries(fuzz_make_mcap_seeds PRIVATE foresight::rt nlohmann_json::nlohmann_json foresight::compile_options)
add_executable(fuzz_make_frame_seeds make_frame_seeds.cpp)
target_link_libraries(fuzz_make_frame_seeds PRIVATE foresight::sim_hil foresight::compile_options)
