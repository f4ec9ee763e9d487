// The libFuzzer entry point of one target: compiled once per fuzz_<name> executable with
// PLANTNERF_FUZZ_FUNCTION set to that target's function (tests/fuzz/CMakeLists.txt).
#include "tests/fuzz/fuzz_targets.h"

#ifndef PLANTNERF_FUZZ_FUNCTION
#error "PLANTNERF_FUZZ_FUNCTION must name a function of tests/fuzz/fuzz_targets.h"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return plantnerf::fuzz::PLANTNERF_FUZZ_FUNCTION(data, size);
}
