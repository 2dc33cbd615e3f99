// sim.json, as every stage that reads physics outcomes reads it (ReadSimFile: export acronym, exemplar,
// report).
#include "fuzz/fuzz_input.h"
#include "io/sim_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "sim.json", [](const auto& f) { gf::ReadSimFile(f); });
}
