// Grasp planning for parallel-jaw grippers (GraspIt's job, done with Bullet, Embree, qhull and NLopt
// kept inside the .cc files). Works on any triangle mesh in the object frame: closed or not, with
// faces oriented or not.
//
// Pipeline (PlanGrasps):
//  1. Candidates. Antipodal: an area-weighted surface point and its normal, the opposite surface
//     along the normal by ray cast (Embree), kept when the grasp axis lies inside both friction cones;
//     then several rotations of the approach about the grasp axis and several depths. Approach
//     sampling: a direction (the object's six axes plus uniform ones) aimed at the object's centre,
//     the first surface hit along it, several depths below it and rotations about it.
//  2. Each candidate (GraspEvaluator): the open gripper must be free of the object and the table
//     (Bullet contactPairTest, object as a btBvhTriangleMeshShape, gripper boxes); then each pad
//     closes alone, stepping by less than its thickness until it collides, and the first
//     free-to-colliding interval is bisected with contactPairTest to `contact_tolerance_m`. The tool
//     frame is re-centred between the two contacts and the whole gripper at that width must be free.
//  3. Quality: force closure, Ferrari-Canny epsilon (L1: the hull of the contacts' primitive
//     wrenches) and the hull volume, soft-finger contacts with the gripper's friction, qhull
//     "Q0 Qt" after a rank check; torques divided by the object's radius about its centre.
//  4. Simulated annealing over the 6-DOF pose from the best distinct samples (GraspIt's schedule,
//     see AnnealOptions), then an NLopt BOBYQA polish of each annealed pose.
//  5. Non-maximum suppression in SE(3) (translation and rotation thresholds, a 180 deg turn about
//     the approach axis being the same grasp), a robust epsilon (mean epsilon over pose
//     perturbations, as Dex-Net) for the kept ones, best first.
// Every random draw comes from Rng(seed, {stage, item}), so output is identical for any thread count.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"
#include "core/progress.h"
#include "grasps/grasp_target.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"

namespace gf {

/// Simulated annealing over the gripper pose, GraspIt's schedule (Ciocarlie's SimAnn after Ingber's
/// very fast annealing): at step k the temperature is T(k) = T0 * exp(-c * k^(1/D)) with D = 6
/// dimensions; a neighbour moves each coordinate by T * step_scale * y, y drawn from Ingber's
/// generating distribution y = sign(u - 1/2) * ((1 + 1/T)^|2u - 1| - 1) (heavy tailed, narrowing as
/// T falls); a worse state is accepted with probability exp(-dE / (T * accept_scale)).
struct AnnealOptions {
  int starts = 12;              ///< annealing runs, each from one of the best distinct samples, >= 0
  int steps = 120;              ///< steps per run, >= 1
  double t0 = 1.0;              ///< initial temperature, > 0
  double cooling = 1.5;         ///< c in T0 * exp(-c * k^(1/6)), > 0
  double step_m = 0.01;         ///< translation step at T = 1 (m), > 0
  double step_deg = 15;         ///< rotation step at T = 1 (deg), > 0
  double accept_scale = 0.05;   ///< energy scale of the acceptance test (epsilon units), > 0
  bool polish = true;           ///< NLopt BOBYQA from each run's best pose
  int polish_evaluations = 40;  ///< objective evaluations per polish, >= 1
  double polish_m = 0.005;      ///< polish bounds: +- this translation (m) ...
  double polish_deg = 8;        ///< ... and +- this rotation (deg)

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// Target-seeded planning (PlanGraspsNearTargets): where a category rule's region holds none of the
/// planned grasps (a mug's rim opposite its handle is a small part of a mug's surface), poses drawn in
/// the region itself, evaluated, annealed and ranked as PlanGrasps' own.
struct TargetSeedOptions {
  int samples = 400;      ///< tool poses drawn in each target's region, >= 1
  int count = 4;          ///< grasps kept per target (at most), >= 1
  int anneal_starts = 4;  ///< annealing runs (anneal's schedule) from the best of them, >= 0

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// The object collision test of grasp planning (GraspPlanOptions::collision).
enum class GraspCollision { kSat, kGjk };
inline constexpr EnumNames<GraspCollision, 2> kGraspCollisionNames{{{GraspCollision::kSat, "sat"},
                                                                     {GraspCollision::kGjk, "gjk"}}};

struct GraspPlanOptions {
  int count = 100;                 ///< grasps returned (at most), >= 1
  int antipodal_samples = 800;     ///< surface points for antipodal sampling, >= 0
  int approach_samples = 120;      ///< approach directions (besides the object's 6 axes), >= 0
  int rotations = 8;               ///< rotations about the grasp (antipodal) or approach axis, >= 1
  std::vector<double> depths_m{-0.01, 0.0, 0.01};  ///< antipodal: tool origin offsets along the approach (m)
  std::vector<double> approach_depths_m{0.01, 0.02, 0.03};  ///< approach: tool origin below the first hit (m)
  /// Object collision test: "sat" (exact separating-axis box-triangle tests over Bullet's BVH, which
  /// stop at the first overlap) or "gjk" (Bullet contactPairTest, GJK/EPA per triangle; about 10x
  /// slower on deep overlaps, same answers up to the boxes' rounded margins).
  GraspCollision collision = GraspCollision::kSat;
  double close_step_m = 0.006;     ///< closing step of a pad (m), < pad thickness
  double contact_tolerance_m = 0.0002;  ///< bisection tolerance of a pad's contact (m), > 0
  double pad_clearance_m = 0.0001;   ///< pads stop this far before the bisected contact (m)
  double pad_compliance_m = 0.0015;  ///< contact patch: surface within this of the pad face at touch (m)
  /// The open gripper must be free along its approach axis from this far back (m); 0 = not checked.
  double approach_check_m = 0.10;
  bool table = true;               ///< collide with the table plane at the mesh's lowest z
  double table_clearance_m = 0.0;  ///< the table plane sits this far below the lowest vertex (m)
  double min_width_m = 0.002;      ///< narrower contacts are rejected (m)
  int cone_edges = 8;              ///< friction cone facets per contact, >= 3
  double torsion_m = 0.005;        ///< soft-finger torsional friction: |tau_n| <= torsion_m * mu * f_n (m)
  bool require_force_closure = true;  ///< returned grasps must be force closure
  double nms_translation_m = 0.01; ///< grasps closer than this ...
  double nms_rotation_deg = 20;    ///< ... and this are the same grasp (m, deg)
  int robust_samples = 8;          ///< pose perturbations for the robust epsilon, >= 0
  double robust_sigma_m = 0.002;   ///< their translation sigma (m)
  double robust_sigma_deg = 3;     ///< their rotation sigma (deg)
  AnnealOptions anneal;
  TargetSeedOptions target;  ///< used by PlanGraspsNearTargets only (grasps --category)

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// Where one pad touches the object (object frame).
struct PadContact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< surface normal facing the pad (unit)
  int side = 0;  ///< -1 / +1 as GripperBox::side
};

struct GraspQuality {
  bool force_closure = false;
  double epsilon = 0;         ///< Ferrari-Canny L1 (N per N of grip force; torques over radius)
  double volume = 0;          ///< grasp wrench space volume
  double robust_epsilon = 0;  ///< mean epsilon over pose perturbations (colliding ones count 0)
  int wrench_rank = 0;
};

/// One evaluated pose.
struct GraspCandidate {
  /// Why it failed, "" when it is a grasp: "open_collision", "table_collision", "pad_missed",
  /// "too_narrow", "too_wide", "closed_collision", "approach_collision".
  std::string failure;
  Eigen::Isometry3d T_obj_grasp = Eigen::Isometry3d::Identity();  ///< re-centred between the contacts
  double width_m = 0;
  std::array<PadContact, 2> contacts{};
  GraspQuality quality;
  /// "antipodal", "axis" (approach along an object axis), "approach", "anneal", "polish"; from
  /// PlanGraspsNearTargets "target", "target+anneal", "target+polish".
  std::string found_by;
  bool ok() const { return failure.empty(); }
  double score() const { return ok() ? quality.epsilon : -1.0; }
};

struct GraspObjectInfo {
  Eigen::AlignedBox3d bounds;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< centre of mass (closed) or area centroid
  double radius_m = 0;     ///< largest vertex distance from the centre (torque normalisation)
  bool closed_mass = false;
  double table_z = 0;      ///< the table plane
};

/// Bullet collision and closing for one gripper on one mesh. Build once (the BVH and ray scene are
/// shared); Evaluate is thread-safe (each thread uses its own Bullet world).
class GraspEvaluator {
 public:
  GraspEvaluator(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& options);
  ~GraspEvaluator();
  GraspEvaluator(const GraspEvaluator&) = delete;
  GraspEvaluator& operator=(const GraspEvaluator&) = delete;

  /// Open-gripper test, closing, re-centring and quality of the tool pose T_obj_tool; the candidate's
  /// T_obj_grasp is that pose re-centred between the contacts.
  GraspCandidate Evaluate(const Eigen::Isometry3d& T_obj_tool) const;
  /// Whether the gripper with pads `opening_m` apart at this pose collides with object or table.
  bool Collides(const Eigen::Isometry3d& T_obj_grasp, double opening_m) const;
  /// First hit of the ray (origin, unit dir) within (t_min, t_max); returns t or -1, normal of the face.
  double RayCast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double t_max,
                 Eigen::Vector3d* normal = nullptr) const;
  const GraspObjectInfo& object() const;
  /// Quality of two contacts (exposed for tests); Evaluate leaves out the hull volume (EvaluateWrenches).
  GraspQuality Quality(const std::array<PadContact, 2>& contacts, bool with_volume = true) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct GraspPlanResult {
  std::vector<GraspCandidate> grasps;  ///< best first (robust epsilon, then epsilon)
  GraspObjectInfo object;
  size_t candidates = 0;        ///< poses evaluated (samples, annealing, polish, robustness)
  size_t sampled = 0;           ///< poses from the samplers
  size_t valid_samples = 0;     ///< of those, grasps
  size_t force_closure_samples = 0;
  std::map<std::string, size_t> failures;  ///< sampled poses by failure
  double seconds = 0;
};

/// Plans up to options.count distinct grasps. @throws WorkError saying why when none is found
/// (wider than the stroke everywhere, too small, too thin...), UsageError for invalid options,
/// ValueError for a mesh without area (callers name their file).
GraspPlanResult PlanGrasps(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& options,
                           uint64_t seed = 0, int threads = 0, const ProgressFn& progress = {});

/// Grasps in the regions of `targets` by the planner's own machinery: options.target.samples poses
/// drawn uniformly in each region (tool point in the ball, approach in the cone, closing within the
/// cone about its axis or any about the approach), evaluated as PlanGrasps' samples (open gripper,
/// approach and table collisions, closing, contact quality), annealed and polished from the best
/// (options.anneal's schedule), suppressed and ranked by robust epsilon. Only grasps that end in their
/// target's region are kept (annealing and re-centring between the contacts may leave it), at most
/// options.target.count per target; found_by "target" ("target+anneal", "target+polish"). An empty
/// result is no error: the region may hold no grasp at all. Same determinism as PlanGrasps.
GraspPlanResult PlanGraspsNearTargets(const TriMesh& mesh, const GripperModel& gripper, const GraspPlanOptions& options,
                                      const std::vector<GraspTarget>& targets, uint64_t seed = 0, int threads = 0);

/// The grasps.json entry of a grasp: T_obj_grasp, width_m, quality{...}, contacts[...], found_by.
GraspRecord ToGraspRecord(const GraspCandidate& grasp);
/// The grasps.json of a plan: grasps best first, plus "object_info" (bounds, centre, radius, table)
/// and "stats" (candidates, failures...).
GraspFile ToGraspFile(const GraspPlanResult& plan, const std::string& gripper, const std::string& object);

/// SE(3) distance terms used by the suppression: translation (m) and rotation (rad), the latter the
/// smaller of the two for a gripper turned 180 deg about its approach axis.
double GraspTranslationDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
double GraspRotationDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace gf
