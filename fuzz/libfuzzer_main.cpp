// libFuzzer entry point; TRAJCAT_FUZZ_TARGET names the function of fuzz/targets.h.
#include "fuzz/targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trajcat::fuzz::TRAJCAT_FUZZ_TARGET(data, size);
}
