// Physics execution of parallel-jaw grasps (Bullet, kept inside the .cc files). One trial: the object
// rests on a table plane as a dynamic body; the gripper (its YAML boxes) flies in from the pre-grasp
// pose `approach_m` back along the tool +z axis, closes its two coupled pads with a set force, lifts,
// optionally shakes (ACRONYM style) and holds. Success: the object was lifted and is still between the
// pads at the end.
//
// Frames (docs/formats.md): the simulation world is the object frame with gravity along -z_obj and the
// table under the object's lowest point, so a grasp is given as T_obj_grasp (tool frame: origin midway
// between the pads, +z approach, +y closing).
//
// Model (measured on the YCB boxes and the objects stage's mug, see sim_test.cc and bench_sim.cc):
// the palm is kinematic (a position-controlled arm); each finger (link + pad boxes) is a dynamic body
// on a powered prismatic joint (btSliderConstraint) whose motor is limited to the grip force, the two
// coupled to stay symmetric about the palm like the 2F-85's linkage. Bullet at 240 Hz, 50 iterations,
// SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING, stepSimulation(dt, 0),
// 1 mm margins. Bullet's point contacts give a pad almost no torsional friction (a box held off its
// centre pivots out at a third of the torque a pad patch holds) and its spinning friction locks at
// any setting, so once the pads hold the object each pad gets a joint to it that is free except for
// the twist about the closing axis, resisted by a zero-velocity motor up to mu * force * pad_torsion_m
// (Coulomb torsion inside the solver; a 0.3 kg bar at 20 N then holds 0.18 N m and twists out at 0.29).
// Concave objects: HACD clusters surface patches whose hulls fill a mug's cavity (measured: a rim
// grasp closes at 22 mm instead of 5, and HACD takes seconds), so "auto" uses a voxel solid merged
// into boxes instead; HACD and GImpact remain selectable.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"
#include "core/progress.h"
#include "gripper/gripper.h"
#include "io/grasp_file.h"

namespace gf {

/// The object's collision shape in Bullet: see SimObjectOptions::collision.
enum class ObjectCollision { kAuto, kConvex, kVoxel, kHacd, kGimpact };
inline constexpr EnumNames<ObjectCollision, 5> kObjectCollisionNames{{{ObjectCollision::kAuto, "auto"},
                                                                      {ObjectCollision::kConvex, "convex"},
                                                                      {ObjectCollision::kVoxel, "voxel"},
                                                                      {ObjectCollision::kHacd, "hacd"},
                                                                      {ObjectCollision::kGimpact, "gimpact"}}};

/// How the object's mesh becomes a Bullet body.
struct SimObjectOptions {
  /// Object mass (kg); 0 = from density and the mesh's volume.
  double mass_kg = 0;
  /// Density (kg/m^3) used when mass_kg is 0. Default 400 (cardboard box with contents, about).
  double density_kg_m3 = 400;
  /// "auto" (convex hull when the mesh is nearly convex, else "voxel"), "convex" (one hull),
  /// "voxel" (the solid voxelised and merged into boxes: keeps cavities and thin walls), "hacd"
  /// (Bullet's HACD on a decimated copy) or "gimpact" (the triangle mesh itself).
  ObjectCollision collision = ObjectCollision::kAuto;
  /// Voxel edge for "voxel" (m); 0 = the smaller of 3 mm and the largest extent / 40. Vertical walls
  /// much thinner than this may open holes: set it below the thinnest wall.
  double voxel_m = 0;
  /// "auto" picks "convex" when volume(mesh) / volume(hull) >= this, in (0, 1].
  double convexity_threshold = 0.9;
  /// HACD runs on a copy decimated (vertex clustering) to at most about this many faces, >= 100.
  int decimate_faces = 2000;
  /// HACD concavity tolerance (m): smaller keeps more parts; also bounds the cells of the decimation.
  double hacd_concavity_m = 0.002;
  /// Most convex parts HACD may return, >= 1.
  int hacd_max_parts = 32;
  /// Most vertices of each convex part's hull, >= 8.
  int hull_max_vertices = 64;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// Scene, gripper control and success criteria of a trial.
struct SimOptions {
  SimObjectOptions object;
  /// Grip force (N); 0 = the gripper file's force_default_n. Must lie in its force range.
  double force_n = 0;
  /// The grip force a trial applies with `gripper` (N): force_n, or the gripper's default when 0.
  double GripForce(const GripperModel& gripper) const { return force_n > 0 ? force_n : gripper.force_default_n; }
  double time_step_s = 1.0 / 240.0;  ///< fixed physics step (s), in (0, 0.02]
  int solver_iterations = 50;        ///< sequential-impulse iterations per step, >= 1
  double margin_m = 0.001;           ///< convex collision margin of the object's shapes (m)
  double object_friction = 0.8;      ///< Coulomb friction of the object's surface (pads use the gripper's)
  double table_friction = 0.5;
  /// Soft-finger torsional friction of the pads: a twist about the contact normal is resisted up to
  /// pad_torsion_m x friction x normal force (m), as in the planner's contact model. 0 = none.
  double pad_torsion_m = 0.005;
  double approach_m = 0.20;          ///< pre-grasp distance back along the approach axis (m)
  double approach_speed_m_s = 0.5;
  double close_time_s = 0.4;         ///< time allowed for the pads to close and settle (s)
  double lift_m = 0.20;              ///< lift height (m), straight up (+z of the world)
  double lift_speed_m_s = 0.4;
  bool shake = false;                ///< shake after lifting (ACRONYM-style)
  double shake_amplitude_m = 0.02;   ///< translational shake amplitude (m)
  double shake_angle_deg = 10;       ///< rotational shake amplitude about the tool x axis (deg)
  double shake_frequency_hz = 3;
  double shake_time_s = 1.0;
  double hold_time_s = 1.0;          ///< hold still after lifting (and shaking) (s)
  /// Per-trial perturbation from the seed: gripper position noise (sigma, m) and rotation (sigma, deg).
  double pose_noise_m = 0.001;
  double pose_noise_deg = 1.0;
  /// Success: the object rose by at least this fraction of lift_m, and ...
  double min_lift_fraction = 0.5;
  /// ... it moved no more than this relative to the tool frame during the hold (m).
  double max_slip_m = 0.03;
  /// Approach: a gripper shape penetrating the object or table deeper than this is a collision (m).
  double approach_penetration_m = 0.002;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

/// The object as the simulator uses it; build once with MakeSimObject, share across trials/threads.
struct SimObject {
  TriMesh mesh;          ///< object frame, metres
  MassProperties mass;   ///< mass_kg set from the options
  ObjectCollision collision = ObjectCollision::kConvex;  ///< resolved: never kAuto
  double convexity = 1;  ///< volume(mesh) / volume(convex hull)
  bool watertight_mass = true;  ///< false: the mesh was open and mass properties come from its hull
  /// Convex parts (object frame), each a point set whose hull is one collision shape ("convex",
  /// "voxel", "hacd"); empty for "gimpact".
  std::vector<Eigen::MatrixX3d> convex_parts;
};

/// Prepares `mesh` for simulation: mass properties (from the mesh, or its convex hull when the mesh
/// is not closed), the collision choice and, for "convex"/"hacd", the convex parts.
/// @throws ValueError when the mesh encloses no volume (flat, empty); callers wrap it in
/// an InputError naming their file.
SimObject MakeSimObject(const TriMesh& mesh, const SimObjectOptions& options = {});

/// One trial's outcome.
struct TrialResult {
  bool success = false;
  double lifted_m = 0;  ///< how far the object's centre of mass rose (m)
  double slip_m = 0;    ///< motion of the object relative to the tool frame from lift start to end (m)
  /// "" on success, else "collision_on_approach", "nothing_between_pads", "slipped" or
  /// "dropped_while_shaking".
  std::string reason;
  double width_m = 0;   ///< pad opening at the end of closing (m)
};

/// Runs one trial per grasp (T_obj_grasp of each record) in input order, each in its own Bullet
/// world; trial i draws its perturbation from Rng(seed, {i}), so results are the same for any
/// `threads` (0 = all cores). @throws UsageError for invalid options.
std::vector<TrialResult> SimulateGrasps(const SimObject& object, const std::vector<GraspRecord>& grasps,
                                        const GripperModel& gripper, const SimOptions& options,
                                        uint64_t seed = 0, int threads = 0,
                                        const ProgressFn& progress = {});

/// One trial of one pose, with an explicit generator id (for callers with their own numbering).
TrialResult SimulateGrasp(const SimObject& object, const Eigen::Isometry3d& T_obj_grasp,
                          const GripperModel& gripper, const SimOptions& options, uint64_t seed,
                          uint64_t trial_id);

/// sim.json: {"results": [{"index","success","lifted_m","slip_m","reason","width_m"}...],
/// "summary": {"trials","successes","success_rate","reasons":{...}}, "settings": {...}}.
nlohmann::json SimResultsToJson(const std::vector<TrialResult>& results, const SimObject& object,
                                const GripperModel& gripper, const SimOptions& options, uint64_t seed);

}  // namespace gf
