// Category YAML (configs/categories/), as exemplar reads it (LoadCategoryRule with a path).
#include "exemplar/exemplar.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "category.yaml",
                                    [](const auto& f) { gf::LoadCategoryRule(f.string()); });
}
