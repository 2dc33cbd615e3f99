// Interop throughput (issue 14's targets).
// export acronym: 2,000 grasps with their physics results and the mesh as one HDF5 file in < 1 s.
// import bigbird: >= 100 depth frames/s on 2 cores, on a box rendered on the BigBIRD-like rig (five
// Carmine depth cameras, 3 deg steps: 600 views; RGB cameras at 1280x1024) and written in BigBIRD's
// layout by scripts/write_bigbird_layout.py (not timed). The import reads every depth .h5, jpg and
// pbm, filters the depth, brings mask and colour into the depth camera and writes the capture's PNGs.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bench.h"
#include "core/json_io.h"
#include "interop/acronym.h"
#include "interop/bigbird.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "render/render.h"
#include "testing/bigbird_folder.h"
#include "testing/grasp_files.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"

namespace gf::bench {
namespace {

namespace fs = std::filesystem;

bool BenchImportBigbird(const BenchContext& c) {
  const fs::path dir(c.work_dir);
  Rig rig = LoadRig(FindRigFile("bigbird_5x_carmine"));
  if (c.quick) {
    rig.steps = 6;
    rig.turntable_step_deg = 60;
  }
  RenderOptions ro;
  ro.object = "box";
  const TriMesh mesh = testing::MakeBox({0.038, 0.089, 0.175}, 4);
  const testing::BigbirdFolder written = testing::WriteBigbirdFolder(
      mesh, rig, ro, dir, "bigbird", "--sensors 1,2,3,4,5 --depth-scales 0.97,1.0,1.03,0.99,1.01", c.threads);
  if (written.writer.code != 0) {
    std::fprintf(stderr, "write_bigbird_layout.py failed: %s%s\n", written.writer.out.c_str(), written.writer.err.c_str());
    return false;
  }
  const double cpu0 = CpuSeconds();
  const BigbirdImportSummary s = ImportBigbird(dir / "bigbird", dir / "imported", {}, c.threads);
  const double cpu_s = CpuSeconds() - cpu0;
  // The machine may be shared: CPU time per frame says what 2 idle cores would do.
  ReportFigure("import bigbird frames", static_cast<double>(s.frames), "frames");
  ReportFigure("import bigbird CPU time per frame", 1e3 * cpu_s / s.frames, "ms");
  ReportFigure("import bigbird frames per 2 CPU-seconds", 2.0 * s.frames / cpu_s, "frames", ">=", 100);
  return ReportFigure("import bigbird throughput (wall)", s.frames / s.seconds, "frames/s", ">=", 100);
}

// The library call as `graspforge export acronym` makes it: reading grasps.json, sim.json and the mesh
// (centimetres, y up, so the unit and axis conversions are in), writing the file.
bool BenchExportAcronym(const BenchContext& c) {
  const fs::path dir(c.work_dir);
  const size_t n = c.quick ? 200 : 2000;
  TriMesh cm = testing::MakeBox({0.05, 0.12, 0.09}, 4);
  cm.V *= 100.0;
  SaveMesh(dir / "box_cm.obj", cm);
  WriteGraspFile(dir / "grasps.json", testing::RandomGrasps(n, "franka_panda", 11));
  WriteJsonFile(dir / "sim.json", testing::FakeSim(n, "franka_panda"));
  AcronymExportOptions o;
  o.mesh.scale = 0.01;
  o.mesh.up = UpAxis::kY;
  const double cpu0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  const AcronymExportSummary s = ExportAcronym(dir / "grasps.json", dir / "sim.json", dir / "box_cm.obj", dir / "box.h5", o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ReportFigure("export acronym grasps", static_cast<double>(s.grasps), "grasps");
  ReportFigure("export acronym CPU time", CpuSeconds() - cpu0, "s", "<=", 1.0);
  return ReportFigure("export acronym time (wall)", wall, "s", "<=", 1.0);
}

}  // namespace
GF_REGISTER_BENCH("export", "export acronym: 2,000 grasps, their physics results and the mesh as one HDF5 file",
                  BenchExportAcronym);
GF_REGISTER_BENCH("import", "import bigbird: depth frames/s of a 600-view BigBIRD object folder", BenchImportBigbird);
}  // namespace gf::bench
