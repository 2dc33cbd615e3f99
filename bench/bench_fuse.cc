// `graspforge bench fuse` (graspforge-bench fuse): segment -> fuse -> mesh on rendered D435 captures of the five YCB boxes, a
// mug, a can and a shoe, measured against the truth (masks, mesh), and Open3D's ScalableTSDFVolume fed
// the same masked depth and poses on the mug (bench/open3d_fuse.py), side by side.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench.h"
#include "core/json_io.h"
#include "core/statistics.h"
#include "io/cloud_io.h"
#include "io/mesh_io.h"
#include "mesh/mesh.h"
#include "objects/objects.h"
#include "render/render.h"
#include "testing/reconstruction_accuracy.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

using testing::CloudScores;
using testing::MaskIoUs;
using testing::MeshScores;
using testing::ScoreCloud;
using testing::ScoreMesh;

fs::path FindOpen3dScript() { return SourceDir() / "bench" / "open3d_fuse.py"; }

struct Timed {
  int code = -1;
  double seconds = 0;
  std::string out;
};

Timed Run(const std::string& cmd, const fs::path& log) {
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system((cmd + " > " + log.string() + " 2>&1").c_str());
  Timed t;
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  t.out = s.str();
  return t;
}

struct Object {
  std::string name;
  bool box;
  TriMesh mesh;
};

bool RunBench(const BenchContext& ctx) {
  const int steps = ctx.quick ? 12 : 72;
  std::vector<Object> objects;
  const std::vector<std::string> boxes = ctx.quick ? std::vector<std::string>{"gelatin"} : YcbBoxNames();
  for (const auto& b : boxes) objects.push_back({b, true, MakeYcbBox(b)});
  objects.push_back({"mug", false, MakeMug()});
  if (!ctx.quick) {
    objects.push_back({"can", false, MakeCylinder(0.033, 0.12)});
    objects.push_back({"shoe", false, MakeShoe()});
  }
  const std::string bin = GraspforgeBinary().string();
  const std::string threads = " --threads " + std::to_string(ctx.threads) + " --quiet";
  std::vector<double> ious;
  double worst_median = 0, worst_p95 = 0, worst_coverage = 1, worst_chamfer = 0, worst_volume = 0, worst_com = 0;
  int watertight = 0;
  double mug_seconds = 0, mug_chamfer = 0;
  fs::path mug_capture;
  bool ok = true;
  for (const auto& obj : objects) {
    const fs::path dir = fs::path(ctx.work_dir) / obj.name;
    const fs::path cap = dir / "capture";
    RenderOptions ro;
    ro.steps = steps;
    ro.turntable_step_deg = 360.0 / steps;
    RenderCapture(obj.mesh, DefaultRig(), ro, cap, 1, ctx.threads);
    const Timed s = Run(bin + " segment --capture " + cap.string() + threads, dir / "segment.log");
    const Timed f = Run(bin + " fuse --capture " + cap.string() + " --out " + (dir / "cloud.ply").string() + threads,
                        dir / "fuse.log");
    const Timed m = Run(bin + " mesh --cloud " + (dir / "cloud.ply").string() + " --out " +
                            (dir / "mesh.ply").string() + threads,
                        dir / "mesh.log");
    if (s.code || f.code || m.code) {
      std::printf("  %s: a stage failed:\n%s%s%s", obj.name.c_str(), s.out.c_str(), f.out.c_str(), m.out.c_str());
      ok = false;
      continue;
    }
    const Capture c = ReadCapture(cap);
    const std::vector<double> iou = MaskIoUs(c);
    ious.insert(ious.end(), iou.begin(), iou.end());
    const CloudScores cs = ScoreCloud(ReadCloud(dir / "cloud.ply"), obj.mesh, ctx.threads);
    const TriMesh mesh = LoadMesh(dir / "mesh.ply");
    const MeshScores ms = ScoreMesh(mesh, obj.mesh, ctx.threads);
    const nlohmann::json mj = ReadJsonFile(dir / "mesh.json");
    const bool wt = ms.watertight && ms.manifold && mj.value("watertight", false);
    watertight += wt;
    worst_median = std::max(worst_median, cs.median_m);
    worst_p95 = std::max(worst_p95, cs.p95_m);
    worst_coverage = std::min(worst_coverage, cs.coverage);
    worst_chamfer = std::max(worst_chamfer, ms.chamfer_m);
    if (obj.box) {
      worst_volume = std::max(worst_volume, ms.volume_error);
      worst_com = std::max(worst_com, ms.com_error_m);
    }
    const double total = s.seconds + f.seconds + m.seconds;
    std::printf("  %-12s IoU med %.3f p05 %.3f | cloud med %.2f p95 %.2f mm cov %.4f | mesh %s chamfer %.2f mm "
                "vol %+.2f%% com %.2f mm | %.2f+%.2f+%.2f s\n",
                obj.name.c_str(), Quantile(iou, 0.5), Quantile(iou, 0.05), cs.median_m * 1e3, cs.p95_m * 1e3,
                cs.coverage, wt ? "watertight" : "NOT watertight", ms.chamfer_m * 1e3,
                100 * (mesh.SignedVolume() / obj.mesh.SignedVolume() - 1), ms.com_error_m * 1e3, s.seconds,
                f.seconds, m.seconds, total);
    std::fflush(stdout);
    if (obj.name == "mug") {
      mug_seconds = total;
      mug_chamfer = ms.chamfer_m;
      mug_capture = cap;
    }
  }
  struct rusage ru;
  getrusage(RUSAGE_CHILDREN, &ru);
  const double peak_mb = ru.ru_maxrss / 1024.0;

  const double n = static_cast<double>(ious.size());
  ok &= ReportFigure("segmentation IoU median", Quantile(ious, 0.5), "", ">=", 0.95);
  ok &= ReportFigure("frames with IoU >= 0.90", std::count_if(ious.begin(), ious.end(), [](double x) { return x >= 0.9; }) / std::max(1.0, n), "", ">=", 0.95);
  ok &= ReportFigure("cloud median distance (worst object)", worst_median * 1e3, "mm", "<=", 1.0);
  ok &= ReportFigure("cloud p95 distance (worst object)", worst_p95 * 1e3, "mm", "<=", 3.0);
  ok &= ReportFigure("surface within 3 mm (worst object)", worst_coverage, "", ">=", 0.98);
  ok &= ReportFigure("watertight manifold meshes", watertight, "", ">=", static_cast<double>(objects.size()));
  ok &= ReportFigure("mesh Chamfer (worst object)", worst_chamfer * 1e3, "mm", "<=", 1.5);
  ok &= ReportFigure("box volume error (worst)", worst_volume * 100, "%", "<=", 3.0);
  ok &= ReportFigure("box centre of mass error (worst)", worst_com * 1e3, "mm", "<=", 2.0);
  ok &= ReportFigure("peak memory of segment/fuse/mesh", peak_mb, "MB", "<=", 2048);

  // Open3D on the same masked depth and poses.
  if (mug_capture.empty()) return false;
  const fs::path o3d_mesh = fs::path(ctx.work_dir) / "mug" / "open3d.ply";
  // Open3D's OpenMP threads spin while waiting by default, which on a shared 2-core machine only
  // burns time; both tools get the same thread count and a passive wait.
  const std::string omp = ctx.threads > 0 ? "OMP_NUM_THREADS=" + std::to_string(ctx.threads) + " " : "";
  // Timings on a shared machine drift: run both side by side twice, alternating, and keep the best.
  const fs::path mug_dir = fs::path(ctx.work_dir) / "mug";
  Timed o;
  double o3d_best = 1e30;
  for (int round = 0; round < 2; ++round) {
    o = Run(omp + "OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 " + FindOpen3dScript().string() + " --capture " +
                mug_capture.string() + " --out " + o3d_mesh.string(),
            mug_dir / "open3d.log");
    try {
      o3d_best = std::min(o3d_best, nlohmann::json::parse(o.out.substr(o.out.rfind('{')))["seconds"].get<double>());
    } catch (...) {
    }
    const Timed s = Run(bin + " segment --capture " + mug_capture.string() + threads, mug_dir / "segment.log");
    const Timed f = Run(bin + " fuse --capture " + mug_capture.string() + " --out " + (mug_dir / "cloud.ply").string() +
                            threads, mug_dir / "fuse.log");
    const Timed m = Run(bin + " mesh --cloud " + (mug_dir / "cloud.ply").string() + " --out " +
                            (mug_dir / "mesh.ply").string() + threads, mug_dir / "mesh.log");
    if (!s.code && !f.code && !m.code) mug_seconds = std::min(mug_seconds, s.seconds + f.seconds + m.seconds);
  }
  nlohmann::json oj;
  try {
    oj = nlohmann::json::parse(o.out.substr(o.out.rfind('{')));
  } catch (...) {
    std::printf("  open3d: did not run (is python3-open3d installed?):\n%s\n", o.out.c_str());
    return false;
  }
  const TriMesh om = LoadMesh(o3d_mesh);
  const MeshScores os = ScoreMesh(om, MakeMug(), ctx.threads);
  const double o3d_seconds = std::min(o3d_best, oj["seconds"].get<double>());
  ReportFigure("open3d mug seconds", o3d_seconds, "s");
  ReportFigure("graspforge mug segment+fuse+mesh seconds", mug_seconds, "s");
  ReportFigure("open3d mug Chamfer", os.chamfer_m * 1e3, "mm");
  ReportFigure("graspforge mug Chamfer", mug_chamfer * 1e3, "mm");
  ReportFigure("open3d mesh watertight (1 = yes)", (oj.value("watertight", false) && os.watertight) ? 1 : 0, "");
  ok &= ReportFigure("time ratio graspforge / open3d", mug_seconds / o3d_seconds, "", "<=", 2.0);
  ok &= ReportFigure("Chamfer ratio graspforge / open3d", mug_chamfer / os.chamfer_m, "", "<=", 1.0);
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("fuse", "segment+fuse+mesh accuracy on 8 rendered objects; Open3D TSDF side by side", RunBench);

}  // namespace gf::bench
