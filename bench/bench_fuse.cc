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

std::vector<Object> BenchObjects(bool quick) {
  std::vector<Object> objects;
  const std::vector<std::string> boxes = quick ? std::vector<std::string>{"gelatin"} : YcbBoxNames();
  for (const auto& b : boxes) objects.push_back({b, true, MakeYcbBox(b)});
  objects.push_back({"mug", false, MakeMug()});
  if (!quick) {
    objects.push_back({"can", false, MakeCylinder(0.033, 0.12)});
    objects.push_back({"shoe", false, MakeShoe()});
  }
  return objects;
}

// segment -> fuse -> mesh on `dir`/capture, each stage a graspforge run with its log in `dir`.
struct Stages {
  Timed segment, fuse, mesh;
  bool ok() const { return !segment.code && !fuse.code && !mesh.code; }
  double seconds() const { return segment.seconds + fuse.seconds + mesh.seconds; }
};

Stages RunStages(const std::string& bin, const fs::path& dir, const std::string& threads) {
  const fs::path cap = dir / "capture";
  Stages st;
  st.segment = Run(bin + " segment --capture " + cap.string() + threads, dir / "segment.log");
  st.fuse = Run(bin + " fuse --capture " + cap.string() + " --out " + (dir / "cloud.ply").string() + threads,
                dir / "fuse.log");
  st.mesh = Run(bin + " mesh --cloud " + (dir / "cloud.ply").string() + " --out " + (dir / "mesh.ply").string() +
                    threads,
                dir / "mesh.log");
  return st;
}

// The worst figures over the objects, and the mug's (the Open3D comparison's object).
struct Accuracy {
  std::vector<double> ious;
  double worst_median = 0, worst_p95 = 0, worst_coverage = 1, worst_chamfer = 0, worst_volume = 0, worst_com = 0;
  int watertight = 0;
  double mug_seconds = 0, mug_chamfer = 0;
  fs::path mug_capture;
};

// Scores one object's masks, cloud and mesh against the truth into `acc`, and prints its line.
void ScoreObject(const Object& obj, const fs::path& dir, const Stages& st, int threads, Accuracy* acc) {
  const fs::path cap = dir / "capture";
  const Capture c = ReadCapture(cap);
  const std::vector<double> iou = MaskIoUs(c);
  acc->ious.insert(acc->ious.end(), iou.begin(), iou.end());
  const CloudScores cs = ScoreCloud(ReadCloud(dir / "cloud.ply"), obj.mesh, threads);
  const TriMesh mesh = LoadMesh(dir / "mesh.ply");
  const MeshScores ms = ScoreMesh(mesh, obj.mesh, threads);
  const nlohmann::json mj = ReadJsonFile(dir / "mesh.json");
  const bool wt = ms.watertight && ms.manifold && mj.value("watertight", false);
  acc->watertight += wt;
  acc->worst_median = std::max(acc->worst_median, cs.median_m);
  acc->worst_p95 = std::max(acc->worst_p95, cs.p95_m);
  acc->worst_coverage = std::min(acc->worst_coverage, cs.coverage);
  acc->worst_chamfer = std::max(acc->worst_chamfer, ms.chamfer_m);
  if (obj.box) {
    acc->worst_volume = std::max(acc->worst_volume, ms.volume_error);
    acc->worst_com = std::max(acc->worst_com, ms.com_error_m);
  }
  std::printf("  %-12s IoU med %.3f p05 %.3f | cloud med %.2f p95 %.2f mm cov %.4f | mesh %s chamfer %.2f mm "
              "vol %+.2f%% com %.2f mm | %.2f+%.2f+%.2f s\n",
              obj.name.c_str(), Quantile(iou, 0.5), Quantile(iou, 0.05), cs.median_m * 1e3, cs.p95_m * 1e3,
              cs.coverage, wt ? "watertight" : "NOT watertight", ms.chamfer_m * 1e3,
              100 * (mesh.SignedVolume() / obj.mesh.SignedVolume() - 1), ms.com_error_m * 1e3, st.segment.seconds,
              st.fuse.seconds, st.mesh.seconds, st.seconds());
  std::fflush(stdout);
  if (obj.name == "mug") {
    acc->mug_seconds = st.seconds();
    acc->mug_chamfer = ms.chamfer_m;
    acc->mug_capture = cap;
  }
}

bool ReportAccuracy(const Accuracy& a, size_t objects) {
  struct rusage ru;
  getrusage(RUSAGE_CHILDREN, &ru);
  const double peak_mb = ru.ru_maxrss / 1024.0;
  const double n = static_cast<double>(a.ious.size());
  const double good_frames = std::count_if(a.ious.begin(), a.ious.end(), [](double x) { return x >= 0.9; });
  bool ok = true;
  ok &= ReportFigure("segmentation IoU median", Quantile(a.ious, 0.5), "", ">=", 0.95);
  ok &= ReportFigure("frames with IoU >= 0.90", good_frames / std::max(1.0, n), "", ">=", 0.95);
  ok &= ReportFigure("cloud median distance (worst object)", a.worst_median * 1e3, "mm", "<=", 1.0);
  ok &= ReportFigure("cloud p95 distance (worst object)", a.worst_p95 * 1e3, "mm", "<=", 3.0);
  ok &= ReportFigure("surface within 3 mm (worst object)", a.worst_coverage, "", ">=", 0.98);
  ok &= ReportFigure("watertight manifold meshes", a.watertight, "", ">=", static_cast<double>(objects));
  ok &= ReportFigure("mesh Chamfer (worst object)", a.worst_chamfer * 1e3, "mm", "<=", 1.5);
  ok &= ReportFigure("box volume error (worst)", a.worst_volume * 100, "%", "<=", 3.0);
  ok &= ReportFigure("box centre of mass error (worst)", a.worst_com * 1e3, "mm", "<=", 2.0);
  ok &= ReportFigure("peak memory of segment/fuse/mesh", peak_mb, "MB", "<=", 2048);
  return ok;
}

// Open3D on the mug's masked depth and poses, against graspforge's segment+fuse+mesh of the same.
bool CompareWithOpen3d(const BenchContext& ctx, const std::string& bin, const std::string& threads, Accuracy* a) {
  const fs::path mug_dir = fs::path(ctx.work_dir) / "mug";
  const fs::path o3d_mesh = mug_dir / "open3d.ply";
  // Open3D's OpenMP threads spin while waiting by default, which on a shared 2-core machine only
  // burns time; both tools get the same thread count and a passive wait.
  const std::string omp = ctx.threads > 0 ? "OMP_NUM_THREADS=" + std::to_string(ctx.threads) + " " : "";
  // Timings on a shared machine drift: run both side by side twice, alternating, and keep the best.
  Timed o;
  double o3d_best = 1e30;
  for (int round = 0; round < 2; ++round) {
    o = Run(omp + "OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 " + FindOpen3dScript().string() + " --capture " +
                a->mug_capture.string() + " --out " + o3d_mesh.string(),
            mug_dir / "open3d.log");
    try {
      o3d_best = std::min(o3d_best, nlohmann::json::parse(o.out.substr(o.out.rfind('{')))["seconds"].get<double>());
    } catch (...) {
    }
    const Stages st = RunStages(bin, mug_dir, threads);
    if (st.ok()) a->mug_seconds = std::min(a->mug_seconds, st.seconds());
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
  ReportFigure("graspforge mug segment+fuse+mesh seconds", a->mug_seconds, "s");
  ReportFigure("open3d mug Chamfer", os.chamfer_m * 1e3, "mm");
  ReportFigure("graspforge mug Chamfer", a->mug_chamfer * 1e3, "mm");
  ReportFigure("open3d mesh watertight (1 = yes)", (oj.value("watertight", false) && os.watertight) ? 1 : 0, "");
  bool ok = true;
  ok &= ReportFigure("time ratio graspforge / open3d", a->mug_seconds / o3d_seconds, "", "<=", 2.0);
  ok &= ReportFigure("Chamfer ratio graspforge / open3d", a->mug_chamfer / os.chamfer_m, "", "<=", 1.0);
  return ok;
}

bool RunBench(const BenchContext& ctx) {
  const int steps = ctx.quick ? 12 : 72;
  const std::vector<Object> objects = BenchObjects(ctx.quick);
  const std::string bin = GraspforgeBinary().string();
  const std::string threads = " --threads " + std::to_string(ctx.threads) + " --quiet";
  Accuracy acc;
  bool ok = true;
  for (const auto& obj : objects) {
    const fs::path dir = fs::path(ctx.work_dir) / obj.name;
    RenderOptions ro;
    ro.steps = steps;
    ro.turntable_step_deg = 360.0 / steps;
    RenderCapture(obj.mesh, DefaultRig(), ro, dir / "capture", 1, ctx.threads);
    const Stages st = RunStages(bin, dir, threads);
    if (!st.ok()) {
      std::printf("  %s: a stage failed:\n%s%s%s", obj.name.c_str(), st.segment.out.c_str(), st.fuse.out.c_str(),
                  st.mesh.out.c_str());
      ok = false;
      continue;
    }
    ScoreObject(obj, dir, st, ctx.threads, &acc);
  }
  ok &= ReportAccuracy(acc, objects.size());
  if (acc.mug_capture.empty()) return false;
  ok &= CompareWithOpen3d(ctx, bin, threads, &acc);
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("fuse", "segment+fuse+mesh accuracy on 8 rendered objects; Open3D TSDF side by side", RunBench);

}  // namespace gf::bench
