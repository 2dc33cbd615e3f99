// import bigbird throughput (issue 14's target: >= 100 depth frames/s on 2 cores): a box rendered on the
// BigBIRD-like rig (five Carmine depth cameras, 3 deg steps: 600 views, RGB cameras at 1280x1024),
// written in BigBIRD's layout by scripts/write_bigbird_layout.py (not timed), then imported. The
// import reads every depth .h5, jpg and pbm, filters the depth, brings mask and colour into the depth
// camera and writes the capture's PNGs.
#include <cstdio>
#include <filesystem>

#include "bench.h"
#include "interop/bigbird.h"
#include "render/render.h"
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
  RenderCapture(mesh, rig, ro, dir / "depth_render", 1, c.threads);
  // The RGB cameras: BigBIRD's 1280x1024 colour images, a little round the arc from the depth cameras.
  Rig rgb = rig;
  rgb.width = 1280;
  rgb.height = 1024;
  rgb.fx = rgb.fy = 1050;
  rgb.cx = 639.5;
  rgb.cy = 511.5;
  for (double& a : rgb.azimuths_deg) a += 2;
  RenderCapture(mesh, rgb, ro, dir / "rgb_render", 1, c.threads);
  const testing::CliResult w = testing::RunShell(
      std::string(GF_SYSTEM_PYTHON3) + " " + (SourceDir() / "scripts/write_bigbird_layout.py").string() +
      " --depth-capture " + (dir / "depth_render").string() + " --rgb-capture " + (dir / "rgb_render").string() +
      " --sensors 1,2,3,4,5 --depth-scales 0.97,1.0,1.03,0.99,1.01 --out " + (dir / "bigbird").string());
  if (w.code != 0) {
    std::fprintf(stderr, "write_bigbird_layout.py failed: %s%s\n", w.out.c_str(), w.err.c_str());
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

}  // namespace
GF_REGISTER_BENCH("import", "import bigbird: depth frames/s of a 600-view BigBIRD object folder", BenchImportBigbird);
}  // namespace gf::bench
