// Physics benchmarks (lib/sim): trials per second on a box and on a mug-like concave mesh, and the
// agreement between the planner's epsilon > 0 and "lifts in simulation" over planned and random
// grasps (when the build has the grasps and objects stages).
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>

#include "bench.h"
#include "core/json_io.h"
#include "core/random.h"
#include "gripper/gripper.h"
#include "sim/sim.h"
#include "testing/meshes.h"
#ifdef GF_SIM_HAVE_OBJECTS
#include "objects/objects.h"
#endif
#ifdef GF_SIM_HAVE_GRASPS
#include "grasps/grasps.h"
#endif

namespace gf::bench {
namespace {


double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// T_obj_grasp of a top-down grasp (approach along -z of the object) at p, closing at `yaw` about z.
Eigen::Isometry3d TopDown(const Eigen::Vector3d& p, double yaw) {
  Eigen::Isometry3d T_obj_grasp = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d approach(0, 0, -1), closing(std::cos(yaw), std::sin(yaw), 0);
  T_obj_grasp.linear().col(0) = closing.cross(approach);
  T_obj_grasp.linear().col(1) = closing;
  T_obj_grasp.linear().col(2) = approach;
  T_obj_grasp.translation() = p;
  return T_obj_grasp;
}

TriMesh BenchBox() {
#ifdef GF_SIM_HAVE_OBJECTS
  return MakeYcbBox("cracker");
#else
  return testing::MakeBox({0.060, 0.158, 0.210}, 4);
#endif
}

TriMesh BenchMug() {
#ifdef GF_SIM_HAVE_OBJECTS
  return MakeMug(MugParams{});
#else
  return testing::MakeCup();
#endif
}

/// Trials per second of top-down grasps near the centre of `mesh` (a mix of lifts and failures, as
/// a planner's output would be), with `threads` threads.
double TrialsPerSecond(const SimObject& object, const GripperModel& gripper, int n, int threads, double z_grasp,
                       double r_xy, int* successes, double* cpu_per_trial = nullptr) {
  std::vector<GraspRecord> grasps(n);
  Rng rng(1, {77});
  for (auto& g : grasps) {
    const double a = rng.Uniform(0, 2 * M_PI), r = rng.Uniform(0, r_xy);
    g.T_obj_grasp = TopDown({r * std::cos(a), r * std::sin(a), z_grasp}, rng.Uniform(-0.2, 0.2));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = CpuSeconds();
  const auto res = SimulateGrasps(object, grasps, gripper, SimOptions{}, 0, threads);
  const double s = Seconds(t0);
  if (cpu_per_trial) *cpu_per_trial = (CpuSeconds() - c0) / n;
  *successes = 0;
  for (const auto& r : res) *successes += r.success;
  return n / s;
}

bool RunSpeed(const BenchContext& c) {
  const GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  bool ok = true;
  const int threads = c.threads > 0 ? c.threads : 2;
  {
    SimObjectOptions oo;
    oo.mass_kg = 0.411;
    const SimObject box = MakeSimObject(BenchBox(), oo);
    const int n = c.quick ? 20 : 400;
    int lifts = 0;
    const double one = TrialsPerSecond(box, gripper, c.quick ? 10 : 100, 1, 0.185, 0.01, &lifts);
    double cpu = 0;
    const double rate = TrialsPerSecond(box, gripper, n, threads, 0.185, 0.01, &lifts, &cpu);
    ReportFigure("box trial, 1 thread (wall)", 1000.0 / one, "ms");
    ReportFigure("box trial CPU time", cpu * 1000, "ms");
    ReportFigure("box trials per second, 2 cores from CPU time", 2.0 / cpu, "1/s");
    ReportFigure("box lifts", double(lifts) / n, "fraction");
    ok &= ReportFigure("box trials per second (" + std::to_string(threads) + " threads)", rate, "1/s", ">=", 100);
  }
  {
    SimObjectOptions oo;
    oo.mass_kg = 0.35;
    const auto t0 = std::chrono::steady_clock::now();
    const SimObject mug = MakeSimObject(BenchMug(), oo);
    ReportFigure("mug preparation (" + std::string(NameOf(kObjectCollisionNames, mug.collision)) + ", " + std::to_string(mug.convex_parts.size()) + " parts)",
                 Seconds(t0) * 1000, "ms");
    // Rim grasps all round the rim, closing radially (one pad inside the cup).
    const int n = c.quick ? 8 : 120;
    const MugParams mp;
    std::vector<GraspRecord> grasps(n);
    for (int i = 0; i < n; ++i) {
      const double a = M_PI * (0.25 + 1.5 * i / n);  // away from the handle at +x
      const double r = mp.outer_radius_m - 0.5 * mp.wall_m;
      grasps[i].T_obj_grasp = TopDown({r * std::cos(a), r * std::sin(a), mp.height_m - 0.015}, a);
    }
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = CpuSeconds();
    const auto res = SimulateGrasps(mug, grasps, gripper, SimOptions{}, 0, threads);
    const double rate = n / Seconds(t1);
    const double cpu = (CpuSeconds() - c1) / n;
    ReportFigure("mug trial CPU time", cpu * 1000, "ms");
    ReportFigure("mug trials per second, 2 cores from CPU time", 2.0 / cpu, "1/s");
    int lifts = 0;
    for (const auto& r : res) lifts += r.success;
    ReportFigure("mug rim lifts", double(lifts) / n, "fraction");
    ok &= ReportFigure("mug trials per second (" + std::to_string(threads) + " threads)", rate, "1/s", ">=", 20);
  }
  return ok;
}

#if defined(GF_SIM_HAVE_GRASPS) && defined(GF_SIM_HAVE_OBJECTS)
struct AgreementObject {
  std::string name;
  TriMesh mesh;
  double mass_kg;
};

/// The YCB boxes, a mug and a can (the first two with --quick).
std::vector<AgreementObject> AgreementObjects(bool quick) {
  std::vector<AgreementObject> objects;
  for (const auto& n : YcbBoxNames()) objects.push_back({n, MakeYcbBox(n), YcbBoxMassKg(n)});
  objects.push_back({"mug", MakeMug(MugParams{}), 0.35});
  objects.push_back({"can", MakeCylinder(0.033, 0.12), 0.35});
  if (quick) objects.resize(2);
  return objects;
}

/// Grasp poses to simulate with the planner's verdict on each.
struct ScoredPoses {
  std::vector<Eigen::Isometry3d> T_obj_grasp;
  std::vector<double> eps;   // epsilon of a force-closure grasp, else 0
  std::vector<int> planned;  // 1: from PlanGrasps, 0: a random approach
};

/// The planner's grasps (none when it finds none).
void AddPlannedGrasps(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& plan_opts,
                      int threads, ScoredPoses* out) {
  try {
    const auto plan = PlanGrasps(mesh, gripper, plan_opts, 1, threads);
    for (const auto& g : plan.grasps) {
      out->T_obj_grasp.push_back(g.T_obj_grasp);
      out->eps.push_back(g.quality.force_closure ? g.quality.epsilon : 0.0);
      out->planned.push_back(1);
    }
  } catch (const std::exception&) {
  }
}

/// Random approach poses: a direction toward the centre, the tool origin 0-4 cm inside the first
/// hit, a random turn about the approach; the evaluator re-centres a pose it can close on.
void AddRandomGrasps(const GraspEvaluator& evaluator, Rng* rng, int n, ScoredPoses* out) {
  const Eigen::Vector3d centre = evaluator.object().center;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d dir = rng->UnitVector();
    if (dir.z() > 0.3) dir.z() = -dir.z();  // from above or the side: the table blocks from below
    const Eigen::Vector3d start = centre - 0.5 * dir;
    const double t = evaluator.RayCast(start, dir, 0, 1.0);
    const Eigen::Vector3d hit = t > 0 ? Eigen::Vector3d(start + t * dir) : centre;
    const Eigen::Vector3d z = dir;
    Eigen::Vector3d y = z.unitOrthogonal();
    const double turn = rng->Uniform(0, M_PI);
    y = Eigen::AngleAxisd(turn, z) * y;
    Eigen::Isometry3d T_obj_tool = Eigen::Isometry3d::Identity();
    T_obj_tool.linear().col(0) = y.cross(z);
    T_obj_tool.linear().col(1) = y;
    T_obj_tool.linear().col(2) = z;
    T_obj_tool.translation() = hit + rng->Uniform(0.0, 0.04) * dir;
    const GraspCandidate cand = evaluator.Evaluate(T_obj_tool);
    out->T_obj_grasp.push_back(cand.ok() ? cand.T_obj_grasp : T_obj_tool);
    out->eps.push_back(cand.ok() && cand.quality.force_closure ? cand.quality.epsilon : 0.0);
    out->planned.push_back(0);
  }
}

/// Counts of [epsilon > 0][lifts], in all and by source ([planned][eps > 0][lifts]).
struct Confusion {
  long counts[2][2] = {{0, 0}, {0, 0}};
  long by_source[2][2][2] = {};
  long total() const { return counts[0][0] + counts[0][1] + counts[1][0] + counts[1][1]; }
};

nlohmann::json CountsJson(const long m[2][2]) {
  return {{"eps_pos_lift", m[1][1]}, {"eps_pos_fail", m[1][0]}, {"eps_zero_lift", m[0][1]}, {"eps_zero_fail", m[0][0]}};
}

/// Simulates the poses on the object; adds them to *confusion and returns the object's own counts.
nlohmann::json SimulateScored(const AgreementObject& o, const GripperModel& gripper, const ScoredPoses& poses,
                              int threads, Confusion* confusion) {
  SimObjectOptions oo;
  oo.mass_kg = o.mass_kg;
  const SimObject object = MakeSimObject(o.mesh, oo);
  std::vector<GraspRecord> recs(poses.T_obj_grasp.size());
  for (size_t i = 0; i < recs.size(); ++i) recs[i].T_obj_grasp = poses.T_obj_grasp[i];
  const auto res = SimulateGrasps(object, recs, gripper, SimOptions{}, 0, threads);
  long m[2][2] = {{0, 0}, {0, 0}};
  for (size_t i = 0; i < res.size(); ++i) {
    const int e = poses.eps[i] > 0, l = res[i].success;
    ++confusion->counts[e][l];
    ++m[e][l];
    ++confusion->by_source[poses.planned[i]][e][l];
  }
  nlohmann::json j = {{"grasps", res.size()}};
  j.update(CountsJson(m));
  return j;
}

/// The figures, the per-source and per-object lines, and sim_agreement.json.
nlohmann::json ReportAgreement(const Confusion& cf, const nlohmann::json& per_object) {
  const auto& counts = cf.counts;
  const long total = cf.total();
  ReportFigure("grasps compared", double(total), "");
  ReportFigure("eps>0 & lifts", double(counts[1][1]), "");
  ReportFigure("eps>0 & fails", double(counts[1][0]), "");
  ReportFigure("eps=0 & lifts", double(counts[0][1]), "");
  ReportFigure("eps=0 & fails", double(counts[0][0]), "");
  const double agree = total ? double(counts[1][1] + counts[0][0]) / total : 0;
  const double precision = counts[1][1] + counts[1][0] ? double(counts[1][1]) / (counts[1][1] + counts[1][0]) : 0;
  ReportFigure("agreement", agree, "fraction");
  ReportFigure("P(lifts | eps>0)", precision, "fraction");
  for (int src : {1, 0}) {
    const auto& b = cf.by_source[src];
    std::printf("  %s grasps: eps>0 lift %ld, eps>0 fail %ld, eps=0 lift %ld, eps=0 fail %ld\n",
                src ? "planned" : "random ", b[1][1], b[1][0], b[0][1], b[0][0]);
  }
  for (const auto& [name, m] : per_object.items())
    std::printf("  %-12s %3d grasps: eps>0 lift %d / fail %d, eps=0 lift %d / fail %d\n", name.c_str(),
                m["grasps"].get<int>(), m["eps_pos_lift"].get<int>(), m["eps_pos_fail"].get<int>(),
                m["eps_zero_lift"].get<int>(), m["eps_zero_fail"].get<int>());
  std::printf("  (sim_agreement.json in the work folder; keep it with --keep)\n");
  return {{"confusion", CountsJson(counts)},
          {"agreement", agree},
          {"precision", precision},
          {"planned", CountsJson(cf.by_source[1])},
          {"random", CountsJson(cf.by_source[0])},
          {"objects", per_object}};
}

/// Confusion matrix of the planner's "epsilon > 0" against "lifts in simulation", on planned grasps
/// and random approach poses over several objects; written to <work>/sim_agreement.json.
bool RunAgreement(const BenchContext& c) {
  const GripperModel gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  const std::vector<AgreementObject> objects = AgreementObjects(c.quick);
  GraspPlanOptions plan_opts;
  plan_opts.count = c.quick ? 5 : 40;
  plan_opts.antipodal_samples = 400;
  plan_opts.approach_samples = 40;
  plan_opts.anneal.starts = 4;
  plan_opts.anneal.steps = 40;
  plan_opts.robust_samples = 0;
  const int random_per_object = c.quick ? 10 : 60;
  Confusion confusion;
  nlohmann::json per_object = nlohmann::json::object();
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t oi = 0; oi < objects.size(); ++oi) {
    const auto& o = objects[oi];
    ScoredPoses poses;
    AddPlannedGrasps(o.mesh, gripper, plan_opts, c.threads, &poses);
    const GraspEvaluator evaluator(o.mesh, gripper, plan_opts);
    Rng rng(2, {oi});
    AddRandomGrasps(evaluator, &rng, random_per_object, &poses);
    per_object[o.name] = SimulateScored(o, gripper, poses, c.threads, &confusion);
  }
  const nlohmann::json j = ReportAgreement(confusion, per_object);
  ReportFigure("agreement run time", Seconds(t0), "s");
  std::filesystem::create_directories(c.work_dir);
  WriteJsonFile(std::filesystem::path(c.work_dir) / "sim_agreement.json", j);
  return c.quick || confusion.total() >= 500;
}
#endif

}  // namespace
GF_REGISTER_BENCH("sim", "physics trials per second: a YCB box (>= 100/s) and a mug (>= 20/s)", RunSpeed);
#if defined(GF_SIM_HAVE_GRASPS) && defined(GF_SIM_HAVE_OBJECTS)
GF_REGISTER_BENCH("sim_agreement",
                  "confusion matrix of epsilon > 0 against lifting in simulation (planned + random grasps)",
                  RunAgreement);
#endif
}  // namespace gf::bench
