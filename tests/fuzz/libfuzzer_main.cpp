// libFuzzer's entry point for one target: compiled once per fuzz executable with
// FORESIGHT_FUZZ_BODY naming that target's body (tests/fuzz/CMakeLists.txt).
#include "fuzz_targets.hpp"

#ifndef FORESIGHT_FUZZ_BODY
#error "FORESIGHT_FUZZ_BODY must name the target's body, e.g. FuzzScene"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return foresight::fuzz::FORESIGHT_FUZZ_BODY(data, size);
}
