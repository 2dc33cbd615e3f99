// 8-bit mask PNGs of a capture, as fuse and labels read them (ReadMaskImage), with the seeds' camera.
#include "fuzz/fuzz_input.h"
#include "io/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const gf::PinholeCamera camera = gf::fuzz::SeedCamera();
  return gf::fuzz::LoadOrTypedError(data, size, "mask.png", [&](const auto& f) { gf::ReadMaskImage(f, camera); });
}
