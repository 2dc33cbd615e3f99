// labels/manifest.jsonl, as validate-labels, infer and evaluate read it (ReadLabelManifest).
#include "fuzz/fuzz_input.h"
#include "io/manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "manifest.jsonl", [](const auto& f) { gf::ReadLabelManifest(f); });
}
