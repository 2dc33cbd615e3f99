// Gripper YAML (configs/grippers/), as grasps, sim and infer read it (LoadGripper).
#include "fuzz/fuzz_input.h"
#include "gripper/gripper.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "gripper.yaml", [](const auto& f) { gf::LoadGripper(f); });
}
