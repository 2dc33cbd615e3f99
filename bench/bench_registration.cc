// graspforge bench registration: the object's mesh registered to the visible cloud of every source view
// of the demo dataset (no augmentation) showing >= 30% of the object, with the global initialisation and
// with plain ICP from the centroid (the paper's baseline). Errors are up to the object's symmetries: a
// box seen in depth alone looks the same turned half way round.
// The dataset: DemoDataset() (bench.h).
// GF_REG_DEBUG=1 prints every view the global initialisation gets wrong.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "bench.h"
#include "core/statistics.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "runtime/registration.h"
#include "runtime/runtime.h"
#include "runtime/sample_inputs.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

struct Tally {
  std::vector<double> t_mm, r_deg, ms;
  int ok = 0;
  void Add(const PoseError& e, double seconds) {
    t_mm.push_back(e.t_m * 1000);
    r_deg.push_back(e.r_deg);
    ms.push_back(seconds * 1000);
    ok += e.t_m <= 0.003 && e.r_deg <= 2;
  }
};

void PrintDistribution(const std::string& name, const Tally& t) {
  std::printf("  %-10s t error mm  p50 %6.2f  p90 %6.2f  p95 %6.2f  max %7.1f | R error deg  p50 %5.2f  p90 %5.2f  "
              "p95 %5.2f  max %6.1f | %5.1f ms\n",
              name.c_str(), Quantile(t.t_mm, 0.5), Quantile(t.t_mm, 0.9), Quantile(t.t_mm, 0.95), Quantile(t.t_mm, 1),
              Quantile(t.r_deg, 0.5), Quantile(t.r_deg, 0.9), Quantile(t.r_deg, 0.95), Quantile(t.r_deg, 1),
              Quantile(t.ms, 0.5));
}

bool Run(const BenchContext& c) {
  const fs::path root = DemoDataset();
  std::vector<fs::path> objects;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root, ec))
    if (fs::exists(e.path() / "labels/manifest.jsonl")) objects.push_back(e.path());
  std::sort(objects.begin(), objects.end());
  if (objects.empty()) {
    std::printf("  (no demo dataset under %s: run `make demo` or set GF_DEMO_DATASET)\n", root.string().c_str());
    return false;
  }
  AlignOptions global, centroid;
  centroid.init = AlignInit::kCentroid;
  InferOptions defaults;
  Tally all_g, all_c, low_g, low_c;  // low: views under 30% visible, for the record
  int skipped = 0;
  for (const auto& dir : objects) {
    const fs::path manifest = dir / "labels/manifest.jsonl";
    const TriMesh mesh = LoadMesh(dir / "labels/mesh.ply");
    const Eigen::MatrixX3d model = SampleMeshSurface(mesh, defaults.library_points, 0);
    const SurfaceSample surface = SampleMeshSurfaceWithNormals(mesh, 20000, 1);
    const auto symmetries = ModelSymmetries(model);
    Tally g, cen;
    int n = 0;
    for (const auto& s : ReadLabelManifest(manifest)) {
      if (s.extra.value("augmentation", nlohmann::json::object()).value("augmented", false)) continue;
      if (c.quick && n >= 6) break;
      ++n;
      const InferInputs in = InferInputsFromSample(s, manifest);
      const bool low = VisibleFraction(surface, *in.T_cam_obj_true, in.image) < 0.3;
      skipped += low;
      const Eigen::MatrixX3d vis = VisibleCloud(in.image);
      const TablePrior table{*in.T_cam_table};
      if (low) {
        for (int pass = 0; pass < 2; ++pass) {
          const AlignResult a = AlignToVisible(model, vis, pass ? centroid : global, table, &in.image);
          (pass ? low_c : low_g).Add(SymmetricPoseError(a.T_cam_obj, *in.T_cam_obj_true, symmetries), a.seconds);
        }
        continue;
      }
      for (int pass = 0; pass < 2; ++pass) {
        const AlignResult a = AlignToVisible(model, vis, pass ? centroid : global, table, &in.image);
        const PoseError e = SymmetricPoseError(a.T_cam_obj, *in.T_cam_obj_true, symmetries);
        (pass ? cen : g).Add(e, a.seconds);
        if (std::getenv("GF_REG_DEBUG") && !pass && !(e.t_m <= 0.003 && e.r_deg <= 2)) {
          const Eigen::Isometry3d T_table_cam = in.T_cam_table->inverse();
          const Eigen::Vector3d dt = T_table_cam.linear() * (a.T_cam_obj.translation() - in.T_cam_obj_true->translation());
          const Eigen::AngleAxisd aa(in.T_cam_obj_true->linear().transpose() * a.T_cam_obj.linear());
          std::printf("    %s t %.1f mm (table %.1f %.1f %.1f) r %.1f deg axis_obj %.2f %.2f %.2f fit %.2f viol %.2f\n",
                      s.id.c_str(), e.t_m * 1000, dt.x() * 1000, dt.y() * 1000, dt.z() * 1000, e.r_deg,
                      aa.axis().x(), aa.axis().y(), aa.axis().z(), a.fitness, a.violation);
        }
        (pass ? all_c : all_g).Add(e, a.seconds);
      }
    }
    std::printf("  %s: %zu views >= 30%% visible, %zu symmetries; within 3 mm & 2 deg: global %d, plain ICP %d\n",
                dir.filename().c_str(), g.t_mm.size(), symmetries.size(), g.ok, cen.ok);
    PrintDistribution("global", g);
    PrintDistribution("plain ICP", cen);
  }
  std::printf("  views under 30%% visible (not in the target): within 3 mm & 2 deg: global %d, plain ICP %d of %zu\n",
              low_g.ok, low_c.ok, low_g.t_mm.size());
  PrintDistribution("global", low_g);
  PrintDistribution("plain ICP", low_c);
  const double n = double(all_g.t_mm.size());
  std::printf("  all objects (%d views under 30%% visible left out):\n", skipped);
  PrintDistribution("global", all_g);
  PrintDistribution("plain ICP", all_c);
  ReportFigure("registration views (>= 30% visible)", n, "views");
  bool ok = ReportFigure("registration global: within 3 mm, 2 deg", n ? 100.0 * all_g.ok / n : 0, "%", ">=", 95);
  ReportFigure("registration plain ICP: within 3 mm, 2 deg", n ? 100.0 * all_c.ok / n : 0, "%");
  ReportFigure("registration global time (median)", Quantile(all_g.ms, 0.5), "ms");
  ReportFigure("registration plain ICP time (median)", Quantile(all_c.ms, 0.5), "ms");
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("registration", "true mesh registered on the demo dataset's views (>= 30% visible): global vs plain ICP",
                  Run);

}  // namespace gf::bench
