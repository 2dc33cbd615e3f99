// cloud.ply, as mesh reads fuse's output or a user's scan (ReadCloud).
#include "fuzz/fuzz_input.h"
#include "io/cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "cloud.ply", [](const auto& f) { gf::ReadCloud(f); });
}
