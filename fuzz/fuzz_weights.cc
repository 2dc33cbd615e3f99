// The weights contract JSON (docs/weights.md), as infer and evaluate read it (ReadNetContract).
#include "fuzz/fuzz_input.h"
#include "io/net_contract.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "gpnet.json", [](const auto& f) { gf::ReadNetContract(f); });
}
