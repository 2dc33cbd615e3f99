// Camera rig YAML (configs/rigs/), as render reads it (LoadRig).
#include "fuzz/fuzz_input.h"
#include "render/render.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "rig.yaml", [](const auto& f) { gf::LoadRig(f); });
}
