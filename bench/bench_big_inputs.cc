// Big inputs (issue 16), each stage run as the real graspforge command and measured on its own (wall
// time and peak resident set, wait4's ru_maxrss):
//  - big-mesh: a 2-million-triangle mesh through render, segment, fuse, mesh, and grasps and sim on the
//    2M mesh itself; every stage within 4 GB.
//  - long-capture: a 10,000-frame capture through segment and fuse, and fuse's peak at a tenth of the
//    frames beside it: neither stage holds the frames, so the peak must not grow with their number.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unordered_map>
#include <vector>

#include "bench.h"
#include "io/mesh_io.h"
#include "testing/noisy_box_capture.h"
#include "testing/peak_memory.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

using testing::MeasuredRun;
using testing::RunMeasured;

constexpr double kMemoryTargetMb = 4096;

// A rounded box (superellipsoid |x/a|^6 + |y/b|^6 + |z/c|^6 = 1, 60 x 100 x 180 mm) resting on z = 0,
// meshed from a cube's faces cut into n x n squares: 12 n^2 triangles, closed, outward facing.
TriMesh MakeSuperellipsoid(int n) {
  const Eigen::Vector3d half(0.03, 0.05, 0.09);
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  // The cube's surface lattice points (integer coordinates in [0, n]^3), each made once.
  std::unordered_map<int64_t, int> index;
  auto vertex = [&](Eigen::Vector3i q) {
    const int64_t key = (static_cast<int64_t>(q.x()) * (n + 1) + q.y()) * (n + 1) + q.z();
    auto [it, fresh] = index.emplace(key, static_cast<int>(V.size()));
    if (fresh) {
      const Eigen::Vector3d d = (2.0 * q.cast<double>() / n - Eigen::Vector3d::Ones()).normalized();
      const double r = std::pow((d.cwiseQuotient(half)).array().abs().pow(6).sum(), -1.0 / 6);
      V.push_back(r * d + Eigen::Vector3d(0, 0, half.z()));
    }
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {0, n}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto at = [&](int di, int dj) {
            Eigen::Vector3i q;
            q[axis] = side, q[u] = i + di, q[v] = j + dj;
            return vertex(q);
          };
          const int a = at(0, 0), b = at(1, 0), c = at(1, 1), d = at(0, 1);
          if (side == n) {
            F.emplace_back(a, b, c), F.emplace_back(a, c, d);
          } else {
            F.emplace_back(a, c, b), F.emplace_back(a, d, c);
          }
        }
    }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = V[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = F[i].transpose();
  return m;
}

// Runs `graspforge <args>` (its log: <dir>/<first word of args>.log), prints its time and peak beside
// each other as `<name> ...`; false when it failed or its peak is over `target_mb`.
bool Stage(const std::string& name, const std::string& args, const fs::path& dir, double target_mb,
           MeasuredRun* run = nullptr) {
  const fs::path log = dir / (args.substr(0, args.find(' ')) + ".log");
  const MeasuredRun r = RunMeasured(GraspforgeBinary().string() + " " + args, log);
  if (run) *run = r;
  ReportFigure(name + " seconds", r.seconds, "s");
  if (r.code != 0) {
    std::printf("  %s failed (exit %d); see %s\n", name.c_str(), r.code, log.string().c_str());
    return false;
  }
  return ReportFigure(name + " peak memory", r.peak_mb, "MB", "<=", target_mb);
}

bool BenchBigMesh(const BenchContext& c) {
  const fs::path dir(c.work_dir);
  // n = 409: 2,007,372 triangles (quick: 60, 43,200).
  const int n = c.quick ? 60 : 409;
  const fs::path mesh = dir / "big.ply";
  SaveMesh(mesh, MakeSuperellipsoid(n));
  ReportFigure("triangles", 12.0 * n * n, "");
  const std::string flags = " --threads " + std::to_string(c.threads) + " --quiet";
  const std::string cap = (dir / "capture").string();
  bool ok = true;
  ok &= Stage("render", "render --mesh " + mesh.string() + " --out " + cap + (c.quick ? " --steps 4" : "") + flags,
              dir, kMemoryTargetMb);
  ok = ok && Stage("segment", "segment --capture " + cap + flags, dir, kMemoryTargetMb);
  ok = ok && Stage("fuse", "fuse --capture " + cap + " --out " + (dir / "cloud.ply").string() + flags, dir,
                   kMemoryTargetMb);
  ok = ok && Stage("mesh",
                   "mesh --cloud " + (dir / "cloud.ply").string() + " --out " + (dir / "mesh.ply").string() +
                       " --mass 0.5" + flags,
                   dir, kMemoryTargetMb);
  // Grasps and physics on the 2M-triangle mesh itself, as a user's scanned mesh would come. Fewer
  // candidates than the defaults' ~16,000: each one's collision test meets ~80 times the triangles of a
  // fused mesh, so the defaults take tens of minutes (the time grows with the count; the peak, the
  // figure judged here, does not).
  const std::string grasps = (dir / "grasps.json").string();
  const bool planned = Stage("grasps", "grasps --mesh " + mesh.string() + " --object big --out " + grasps +
                                           " --count 20 --set antipodal_samples=200 --set approach_samples=20" +
                                           flags,
                             dir, kMemoryTargetMb);
  ok &= planned;
  ok = planned && Stage("sim",
                        "sim --mesh " + mesh.string() + " --grasps " + grasps + " --out " +
                            (dir / "sim.json").string() + " --mass 0.5" + flags,
                        dir, kMemoryTargetMb) &&
       ok;
  return ok;
}

bool BenchLongCapture(const BenchContext& c) {
  const fs::path dir(c.work_dir);
  const size_t frames = c.quick ? 1000 : 10000;
  const std::string flags = " --threads " + std::to_string(c.threads) + " --quiet";
  // 72 distinct 320 x 240 frames of a box (3 cameras x 24 steps), named again and again.
  testing::SynthOptions so;
  so.steps = 24;
  bool ok = true;
  MeasuredRun fuse[2];
  for (int k = 0; k < 2; ++k) {
    const size_t count = k == 0 ? frames / 10 : frames;
    const fs::path run_dir = dir / std::to_string(count);
    const fs::path cap = run_dir / "capture";
    testing::WriteSyntheticCapture(cap, {{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}}}, so);
    testing::RepeatFrames(cap, count);
    const std::string tag = std::to_string(count) + " frames: ";
    ok &= Stage(tag + "segment", "segment --capture " + cap.string() + flags, run_dir, kMemoryTargetMb);
    ok = ok && Stage(tag + "fuse", "fuse --capture " + cap.string() + " --out " + (run_dir / "cloud.ply").string() + flags,
                     run_dir, kMemoryTargetMb, &fuse[k]);
  }
  if (!ok) return false;
  // The frames are never all in memory: ten times the frames may not cost more than a few MB more
  // (capture.json's frame list, the bounds' extreme values).
  return ReportFigure("fuse peak growth, 10x the frames", fuse[1].peak_mb - fuse[0].peak_mb, "MB", "<=", 32);
}

}  // namespace

GF_REGISTER_BENCH("big-mesh", "a 2M-triangle mesh through render, segment, fuse, mesh, grasps, sim: time and peak memory",
                  BenchBigMesh);
GF_REGISTER_BENCH("long-capture", "a 10,000-frame capture through segment and fuse: time and peak memory",
                  BenchLongCapture);

}  // namespace gf::bench
