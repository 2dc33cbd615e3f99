// grasps.json, as sim, exemplar and export read it (ReadGraspFile).
#include "fuzz/fuzz_input.h"
#include "io/grasp_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "grasps.json", [](const auto& f) { gf::ReadGraspFile(f); });
}
