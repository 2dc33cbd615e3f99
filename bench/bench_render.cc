// Benchmark: 216 frames of a 25k-triangle mesh, noise and PNG writing included (target: <= 3 s on
// 2 cores).
#include <chrono>
#include <ctime>
#include <filesystem>

#include "bench.h"
#include "objects/objects.h"
#include "render/render.h"

namespace gf::bench {
namespace {

bool RunRenderBench(const BenchContext& c) {
  // A cracker-sized box refined to ~25k triangles (what a fused YCB mesh typically has).
  const TriMesh mesh = MakeRoundedBox({0.06, 0.158, 0.21}, 0.003, 0.0033);
  Rig rig = DefaultRig();
  RenderOptions opts;
  if (c.quick) opts.steps = 4;
  const std::clock_t cpu0 = std::clock();
  const auto r = RenderCapture(mesh, rig, opts, std::filesystem::path(c.work_dir) / "capture", 1, c.threads);
  // CPU time over all threads: on a shared, loaded machine wall time says little, CPU / cores does.
  const double cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  ReportFigure("CPU time, all threads", cpu_s, "s");
  ReportFigure("triangles", static_cast<double>(mesh.num_faces()), "");
  ReportFigure("frames", static_cast<double>(r.frames), "");
  ReportFigure("frames/s", r.frames / r.seconds, "frames/s");
  if (c.quick) {
    ReportFigure("seconds", r.seconds, "s");
    return true;
  }
  return ReportFigure("216 frames incl. noise + PNG", r.seconds, "s", "<=", 3.0);
}

}  // namespace
GF_REGISTER_BENCH("render", "216 frames of a 25k-triangle mesh with noise and PNG writing", RunRenderBench);
}  // namespace gf::bench
