// 16-bit depth PNGs of a capture, as segment and fuse read them (ReadDepthImage), with the seeds' camera.
#include "fuzz/fuzz_input.h"
#include "io/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const gf::PinholeCamera camera = gf::fuzz::SeedCamera();
  return gf::fuzz::LoadOrTypedError(data, size, "depth.png", [&](const auto& f) { gf::ReadDepthImage(f, camera); });
}
