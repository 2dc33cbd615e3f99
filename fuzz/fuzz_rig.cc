// Camera rig YAML (configs/rigs/), as render and report read it (LoadRig).
#include "fuzz/fuzz_input.h"
#include "io/rig.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "rig.yaml", [](const auto& f) { gf::LoadRig(f); });
}
