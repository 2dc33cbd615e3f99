// Meshes through assimp, as every stage's --mesh (LoadMesh); built once per extension
// (GF_FUZZ_MESH_EXT), since assimp picks its reader by the extension first.
#include "fuzz/fuzz_input.h"
#include "io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, std::string("mesh") + GF_FUZZ_MESH_EXT,
                                    [](const auto& f) { gf::LoadMesh(f); });
}
