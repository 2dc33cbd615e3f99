// sim.json, as `export acronym` reads it (ExportAcronym, with a fixed valid grasps.json of two grasps
// and a box mesh beside the fuzzed sim.json).
#include "fuzz/fuzz_input.h"
#include "interop/acronym.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"

namespace {

// grasps.json and mesh.ply, once per process.
void WriteFixedInputs() {
  static const bool written = [] {
    gf::TriMesh box;
    box.V.resize(8, 3);
    for (int i = 0; i < 8; ++i)
      box.V.row(i) << (i & 1 ? 0.03 : -0.03), (i & 2 ? 0.04 : -0.04), (i & 4 ? 0.1 : 0.0);
    box.F.resize(12, 3);
    box.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
    gf::SaveMesh(gf::fuzz::WorkDir() / "mesh.ply", box);
    gf::GraspFile grasps;
    grasps.gripper = "robotiq_2f85";
    grasps.object = "box";
    for (int i = 0; i < 2; ++i) {
      gf::GraspRecord g;
      g.T_obj_grasp.translation() << 0, 0, 0.05 + 0.01 * i;
      g.width_m = 0.06;
      grasps.grasps.push_back(g);
    }
    gf::WriteGraspFile(gf::fuzz::WorkDir() / "grasps.json", grasps);
    return true;
  }();
  (void)written;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  WriteFixedInputs();
  return gf::fuzz::LoadOrTypedError(data, size, "sim.json", [](const auto& f) {
    const auto& dir = gf::fuzz::WorkDir();
    gf::ExportAcronym(dir / "grasps.json", f, dir / "mesh.ply", dir / "out.h5", gf::AcronymExportOptions{});
  });
}
