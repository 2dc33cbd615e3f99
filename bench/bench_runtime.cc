// graspforge bench runtime: GPNet (ResNet-34 trunks at 128^2) + SRNet + alignment + snapping per image,
// per stage, model loading excluded; and training steps/s of both networks (PyTorch, batch 16).
// The untrained full-size networks come from scripts/export_random_weights.py, run here.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>

#include "bench.h"
#include "core/json_io.h"
#include "core/statistics.h"
#include "core/transform.h"
#include "runtime/runtime.h"
#include "testing/meshes.h"
#include "testing/synthetic_view.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

using testing::LObjectMesh;
using testing::RenderSyntheticView;
using testing::SyntheticView;

// The scripts folder: $GF_SOURCE_DIR/scripts, else the source tree's.
fs::path ScriptsDir() {
  if (const char* env = std::getenv("GF_SOURCE_DIR")) return fs::path(env) / "scripts";
  return SourceDir() / "scripts";
}

bool Run(const BenchContext& c) {
  const std::string arch = c.quick ? "tiny" : "resnet34";
  const int size = c.quick ? 64 : 128;
  const fs::path dir = fs::path(c.work_dir) / "weights";
  const std::string cmd = "/usr/bin/python3 " + (ScriptsDir() / "export_random_weights.py").string() + " --out " +
                          dir.string() + " --arch " + arch + " --size " + std::to_string(size) +
                          " --train-steps " + (c.quick ? "1" : "3") + " --threads " +
                          std::to_string(c.threads > 0 ? c.threads : 2) + " > " + (dir.string() + ".json") + " 2> " +
                          (dir.string() + ".log");
  fs::create_directories(dir);
  if (std::system(cmd.c_str()) != 0) {
    std::printf("  (exporting the networks failed: see %s.log; python3-torch installed?)\n", dir.string().c_str());
    return false;
  }
  bool ok = true;
  {
    std::ifstream in(dir.string() + ".json");
    nlohmann::json j;
    in >> j;
    ReportFigure("train gpnet " + arch + " " + std::to_string(size) + "px batch 16", j.value("gpnet_steps_per_s", 0.0), "steps/s");
    ReportFigure("train srnet " + arch + " " + std::to_string(size) + "px batch 16", j.value("srnet_steps_per_s", 0.0), "steps/s");
  }
  if (c.threads > 0) cv::setNumThreads(c.threads);
  OnnxNet gpnet(dir / "gpnet.json"), srnet(dir / "srnet.json");
  const TriMesh mesh = LObjectMesh();
  const Eigen::MatrixX3d dense = SampleMeshSurface(mesh, c.quick ? 40000 : 150000, 1);
  InferOptions opts;
  opts.proposal = Proposal::kGpnet;
  opts.refine = Refine::kSrnet;
  std::map<std::string, std::vector<double>> ms;
  const int views = c.quick ? 2 : 8;
  for (int k = 0; k < views; ++k) {
    const SyntheticView v = RenderSyntheticView(mesh, dense, 45, 45.0 * k + 5, 0.001, k);
    InferInputs in;
    in.image = v.image;
    in.gpnet = &gpnet;
    in.srnet = &srnet;
    in.T_cam_table = v.T_cam_table;
    in.seed = k;
    timespec c0, c1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    const InferResult r = RunInfer(in, opts);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    if (k == 0 && views > 1) continue;  // warm-up
    // CPU time of all threads: on a shared machine the wall time includes waiting for the cores.
    ms["cpu_time_all_threads"].push_back((c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6);
    for (const auto& [name, t] : r.stage_ms) ms[name].push_back(t);
  }
  for (const auto& [name, v] : ms)
    if (name != "total") ReportFigure("infer " + name, Median(v), "ms");
  ok &= ReportFigure("infer total (gpnet+srnet+align+snap)", Median(ms["total"]), "ms", "<=", 150);

  // Registration of the true mesh on synthetic views of an asymmetric L-object (the demo dataset's own
  // views: bench registration): global initialisation against plain ICP.
  const Eigen::MatrixX3d model = SampleMeshSurface(mesh, 3000, 2);
  AlignOptions global, centroid;
  centroid.init = AlignInit::kCentroid;
  int n = 0, ok_g = 0, ok_c = 0;
  std::vector<double> tg, tc;
  for (double elev : {25.0, 45.0, 65.0})
    for (int k = 0; k < (c.quick ? 2 : 24); ++k) {
      const SyntheticView v = RenderSyntheticView(mesh, dense, elev, 15.0 * k + 5, 0.001, 100 + k);
      if (v.visible_fraction < 0.3) continue;
      ++n;
      const Eigen::MatrixX3d vis = VisibleCloud(v.image);
      for (int pass = 0; pass < 2; ++pass) {
        const AlignResult a = AlignToVisible(model, vis, pass ? centroid : global, TablePrior{v.T_cam_table}, &v.image);
        const double t = (a.T_cam_obj.translation() - v.T_cam_obj.translation()).norm();
        const double deg = RotationAngle(a.T_cam_obj.linear(), v.T_cam_obj.linear()) * 180 / M_PI;
        (pass ? ok_c : ok_g) += t <= 0.003 && deg <= 2;
        (pass ? tc : tg).push_back(a.seconds * 1000);
      }
    }
  ReportFigure("L-object registration views (>= 30% visible)", n, "views");
  ok &= ReportFigure("L-object global: within 3 mm, 2 deg", n ? 100.0 * ok_g / n : 0, "%", ">=", 95);
  ReportFigure("L-object plain ICP from centroid", n ? 100.0 * ok_c / n : 0, "%");
  ReportFigure("L-object global time (median)", Median(tg), "ms");
  ReportFigure("L-object plain ICP time (median)", Median(tc), "ms");
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("runtime", "GPNet + SRNet + alignment + snapping per image; training steps/s; registration", Run);

}  // namespace gf::bench
