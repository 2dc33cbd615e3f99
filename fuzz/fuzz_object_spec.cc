// Object spec YAML (configs/objects/), as objects reads it (LoadObjectSpecs).
#include "fuzz/fuzz_input.h"
#include "objects/objects.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "objects.yaml", [](const auto& f) { gf::LoadObjectSpecs(f); });
}
