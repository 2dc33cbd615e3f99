// capture.json, as segment, fuse and labels read it (ReadCapture).
#include "fuzz/fuzz_input.h"
#include "io/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "capture.json", [](const auto& f) { gf::ReadCapture(f); });
}
