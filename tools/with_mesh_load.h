// A stage's options together with how the command reads its --mesh, for the commands whose library
// stage takes a mesh already loaded (grasps, sim, exemplar, validate-labels, infer). Written as one
// <stage>.options.yaml, the file then regenerates the stage's output: without the mesh's scale and up
// axis, a centimetre y-up mesh would be re-read as metres z-up.
#pragma once

#include <string>

#include "core/options.h"
#include "io/mesh_io.h"

namespace gf::cli {

template <class StageOptions>
struct WithMeshLoad {
  StageOptions stage;
  MeshLoadOptions mesh;

  // The stage's keys stay where they were (users' --config files and --set keys keep working);
  // the mesh's are added under "mesh.".
  void Serialize(OptionsVisitor* v) {
    stage.Serialize(v);
    v->Visit("mesh", &mesh, "how --mesh is read");
  }
  std::string Check() const {
    if (std::string why = stage.Check(); !why.empty()) return why;
    return mesh.Check();
  }
};

}  // namespace gf::cli
