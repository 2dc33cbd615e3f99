// 16-bit depth PNGs of a capture, as segment and fuse read them (ReadDepthImage); the seeds are of the
// camera's size (32 x 24), so decoding gets past the size check.
#include "fuzz/fuzz_input.h"
#include "io/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  gf::PinholeCamera camera;
  camera.width = 32;
  camera.height = 24;
  camera.fx = camera.fy = 30;
  camera.cx = 15.5;
  camera.cy = 11.5;
  return gf::fuzz::LoadOrTypedError(data, size, "depth.png", [&](const auto& f) { gf::ReadDepthImage(f, camera); });
}
