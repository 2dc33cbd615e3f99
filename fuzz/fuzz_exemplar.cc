// exemplar.json, as labels and infer read it (ReadExemplarFile).
#include "fuzz/fuzz_input.h"
#include "io/grasp_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "exemplar.json", [](const auto& f) { gf::ReadExemplarFile(f); });
}
