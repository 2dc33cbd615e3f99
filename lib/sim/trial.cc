// One grasp trial as its phases (settle, approach, close, lift, shake, hold) on a TrialScene, the
// batch runner and sim.json (sim.h).
#include <LinearMath/btQuickprof.h>
#include <LinearMath/btScalar.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "sim/bullet_convert.h"
#include "sim/sim.h"
#include "sim/world.h"

namespace gf {
namespace sim_internal {
namespace {

/// Settling: at most this long (s) ...
constexpr double kSettleTime_s = 0.5;
/// ... and at least this many steps, so that the object has met the table before it counts as resting.
constexpr int kSettleMinSteps = 5;
/// The object rests once it moves slower than this (m/s) and turns slower than this (rad/s).
constexpr double kRestSpeed_m_s = 0.005;
constexpr double kRestSpin_rad_s = 0.05;
/// The approach hit the object when it pushed the object's centre further than this multiple of
/// approach_penetration_m (a push, unlike a penetration, leaves no overlap to measure).
constexpr double kApproachPushFactor = 2.5;
/// Closing ends when the opening changed by less than this per step (m; 4.8 mm/s at 240 Hz) ...
constexpr double kClosedStepChange_m = 2e-5;
/// ... for this many steps in a row, and not before this many steps (the pads start at rest).
constexpr int kClosedStillSteps = 8;
constexpr int kCloseMinSteps = 10;
/// Pads closed to within this of their stops (m) hold nothing.
constexpr double kEmptyGripMargin_m = 0.001;
/// While lifted, a pad keeps its grip while it has a contact point with the object closer than this
/// (m): looser than the held test, so that a pad rocking on the surface does not count as lost ...
constexpr double kGripContact_m = 0.005;
/// ... and the object is dropped once neither pad has had one for this long (s).
constexpr double kLostTime_s = 0.1;

/// The trial's error of the executed grasp frame against the planned one (T_planned_executed).
Eigen::Isometry3d PoseNoise(const SimOptions& o, uint64_t seed, uint64_t trial_id) {
  Rng rng(seed, {trial_id, stream::kSimPoseNoise});
  Eigen::Isometry3d T_planned_executed = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d t(rng.Normal(0, o.pose_noise_m), rng.Normal(0, o.pose_noise_m), rng.Normal(0, o.pose_noise_m));
  const Eigen::Vector3d axis = rng.UnitVector();
  const double angle = rng.Normal(0, o.pose_noise_deg * M_PI / 180.0);
  T_planned_executed.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  T_planned_executed.translation() = t;
  return T_planned_executed;
}

void NoProfileEnter(const char*) {}
void NoProfileLeave() {}

/// Bullet's built-in profiler is process-global; trials run in parallel, so turn it off once.
void DisableBulletProfiler() {
  static std::once_flag once;
  std::call_once(once, [] {
    btSetCustomEnterProfileZoneFunc(&NoProfileEnter);
    btSetCustomLeaveProfileZoneFunc(&NoProfileLeave);
  });
}

/// Counts the steps in a row in which neither pad touched the object.
class DropWatch {
 public:
  explicit DropWatch(double dt) : limit_(int(kLostTime_s / dt) + 1) {}
  /// After a step: whether the object has now been out of both pads' grip for kLostTime_s.
  bool Dropped(TrialScene* t) {
    lost_steps_ = t->PadTouches(0, kGripContact_m) || t->PadTouches(1, kGripContact_m) ? 0 : lost_steps_ + 1;
    return lost_steps_ >= limit_;
  }

 private:
  int limit_;
  int lost_steps_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The phases. Each steps the scene; the ones that can end the trial say whether it goes on.

/// Lets the object settle on the table while the open gripper waits at the pre-grasp pose.
void Settle(TrialScene* t, double dt) {
  for (int i = 0; i < int(kSettleTime_s / dt); ++i) {
    t->DriveFingers(kOpenFingerSpeed_m_s);
    t->Step();
    if (i >= kSettleMinSteps && t->ObjectAtRest(kRestSpeed_m_s, kRestSpin_rad_s)) break;
  }
}

/// Moves the open gripper along the tool's +z from the pre-grasp to T_world_grasp; false when it
/// penetrates the object or table, or pushes the object from where it rested (p_world_rest).
bool Approach(TrialScene* t, const Eigen::Isometry3d& T_world_grasp, const Eigen::Vector3d& p_world_rest,
              const SimOptions& o) {
  const int n_approach = std::max(1, int(std::ceil(o.approach_m / o.approach_speed_m_s / o.time_step_s)));
  for (int i = 1; i <= n_approach; ++i) {
    const double s = double(i) / n_approach;
    t->SetPalm(T_world_grasp * Translate({0, 0, -o.approach_m * (1 - s)}));
    t->DriveFingers(kOpenFingerSpeed_m_s);
    t->Step();
    const double moved = (t->ObjectCentre() - p_world_rest).norm();
    if (t->GripperPenetration() > o.approach_penetration_m || moved > kApproachPushFactor * o.approach_penetration_m)
      return false;
  }
  return true;
}

/// Closes the pads with the grip force until they stop (or close_time_s runs out); returns the
/// opening.
double Close(TrialScene* t, const SimOptions& o) {
  const int n_close = std::max(1, int(std::ceil(o.close_time_s / o.time_step_s)));
  int still = 0;
  double last_opening = t->Opening();
  for (int i = 0; i < n_close; ++i) {
    t->DriveFingers(kCloseFingerSpeed_m_s);
    t->Step();
    const double opening = t->Opening();
    still = std::abs(opening - last_opening) < kClosedStepChange_m ? still + 1 : 0;
    last_opening = opening;
    if (still >= kClosedStillSteps && i > kCloseMinSteps) break;
  }
  return t->Opening();
}

/// Lifts the tool straight up by lift_m from T_world_tool_closed, with a smooth (cosine) start and
/// stop so that the grip is not jerked; false when the object dropped.
bool Lift(TrialScene* t, const Eigen::Isometry3d& T_world_tool_closed, DropWatch* watch, const SimOptions& o) {
  const int n_lift = std::max(1, int(std::ceil(o.lift_m / o.lift_speed_m_s / o.time_step_s)));
  bool dropped = false;
  for (int i = 1; i <= n_lift && !dropped; ++i) {
    const double s = 0.5 - 0.5 * std::cos(M_PI * double(i) / n_lift);
    t->SetPalm(Translate({0, 0, o.lift_m * s}) * T_world_tool_closed);
    t->DriveFingers(kCloseFingerSpeed_m_s);
    t->Step();
    dropped = watch->Dropped(t);
  }
  return !dropped;
}

/// Shakes the lifted tool (ACRONYM style): up and down by shake_amplitude_m while tilting about a
/// random horizontal tool axis by shake_angle_deg, for shake_time_s; false when the object dropped.
bool Shake(TrialScene* t, const Eigen::Isometry3d& T_world_tool_lifted, DropWatch* watch, const SimOptions& o,
           uint64_t seed, uint64_t trial_id) {
  const double dt = o.time_step_s;
  Rng rng(seed, {trial_id, stream::kSimShake});
  const double phi = rng.Uniform(0, 2 * M_PI);
  const Eigen::Vector3d axis_tool(std::cos(phi), std::sin(phi), 0);  // perpendicular to the approach
  const int n_shake = int(std::ceil(o.shake_time_s / dt));
  bool dropped = false;
  for (int i = 1; i <= n_shake && !dropped; ++i) {
    const double time = i * dt;
    // Amplitude ramps in and out over a quarter period so that velocities stay continuous.
    const double ramp = std::min({1.0, time * o.shake_frequency_hz * 4, (o.shake_time_s - time) * o.shake_frequency_hz * 4});
    const double wave = ramp * std::sin(2 * M_PI * o.shake_frequency_hz * time);
    // The tilted tool frame in the lifted one.
    Eigen::Isometry3d T_lifted_tool = Eigen::Isometry3d::Identity();
    T_lifted_tool.linear() = Eigen::AngleAxisd(wave * o.shake_angle_deg * M_PI / 180, axis_tool).toRotationMatrix();
    t->SetPalm(Translate({0, 0, o.shake_amplitude_m * wave}) * T_world_tool_lifted * T_lifted_tool);
    t->DriveFingers(kCloseFingerSpeed_m_s);
    t->Step();
    dropped = watch->Dropped(t);
  }
  if (!dropped) t->SetPalm(T_world_tool_lifted);
  return !dropped;
}

/// Holds the tool still at T_world_tool_lifted for hold_time_s; false when the object dropped.
bool Hold(TrialScene* t, const Eigen::Isometry3d& T_world_tool_lifted, DropWatch* watch, const SimOptions& o) {
  const int n_hold = int(std::ceil(o.hold_time_s / o.time_step_s));
  bool dropped = false;
  for (int i = 0; i < n_hold && !dropped; ++i) {
    t->SetPalm(T_world_tool_lifted);
    t->DriveFingers(kCloseFingerSpeed_m_s);
    t->Step();
    dropped = watch->Dropped(t);
  }
  return !dropped;
}

/// The object's centre of mass in the tool frame.
Eigen::Vector3d ObjectCentreInTool(const TrialScene& t) { return t.T_world_tool().inverse() * t.ObjectCentre(); }

}  // namespace
}  // namespace sim_internal

TrialResult SimulateGrasp(const SimObject& object, const Eigen::Isometry3d& T_obj_grasp, const GripperModel& gripper,
                          const SimOptions& o, uint64_t seed, uint64_t trial_id) {
  using namespace sim_internal;
  DisableBulletProfiler();
  TrialResult result;
  // World: the object frame with the table (z = 0) under the object's lowest point, raised by the
  // collision margin so that the resting object does not start in penetration. The executed grasp
  // is the planned one perturbed; the open gripper starts approach_m back along its approach axis.
  const double z_low = object.mesh.V.col(2).minCoeff();
  const Eigen::Isometry3d T_world_obj0 = Translate({0, 0, -z_low + o.margin_m});
  const Eigen::Isometry3d T_world_grasp = T_world_obj0 * T_obj_grasp * PoseNoise(o, seed, trial_id);
  const Eigen::Isometry3d T_world_tool_pre = T_world_grasp * Translate({0, 0, -o.approach_m});
  TrialScene t(object, gripper, o);
  t.Build(T_world_obj0, T_world_tool_pre);

  Settle(&t, o.time_step_s);
  const Eigen::Vector3d p_world_rest = t.ObjectCentre();
  if (!Approach(&t, T_world_grasp, p_world_rest, o)) {
    result.reason = "collision_on_approach";
    return result;
  }
  result.width_m = Close(&t, o);
  if (result.width_m < gripper.stroke_min_m + kEmptyGripMargin_m || !t.Held()) {
    result.reason = "nothing_between_pads";
    return result;
  }
  t.AddPadTorsion();

  // From here on the object is tracked in the tool frame.
  const Eigen::Isometry3d T_world_tool_closed = t.T_world_tool();
  const Eigen::Vector3d p_tool_held = ObjectCentreInTool(t);
  DropWatch watch(o.time_step_s);
  bool dropped = !Lift(&t, T_world_tool_closed, &watch, o);
  const Eigen::Isometry3d T_world_tool_lifted = Translate({0, 0, o.lift_m}) * T_world_tool_closed;
  const bool dropped_shaking = o.shake && !dropped && !Shake(&t, T_world_tool_lifted, &watch, o, seed, trial_id);
  if (!dropped && !dropped_shaking) dropped = !Hold(&t, T_world_tool_lifted, &watch, o);

  result.lifted_m = t.ObjectCentre().z() - p_world_rest.z();
  result.slip_m = (ObjectCentreInTool(t) - p_tool_held).norm();
  const bool lifted = result.lifted_m >= o.min_lift_fraction * o.lift_m;
  if (dropped_shaking) {
    result.reason = "dropped_while_shaking";
  } else if (dropped || !lifted || result.slip_m > o.max_slip_m || !t.Held()) {
    result.reason = "slipped";
  } else {
    result.success = true;
  }
  return result;
}

std::vector<TrialResult> SimulateGrasps(const SimObject& object, const std::vector<GraspRecord>& grasps,
                                        const GripperModel& gripper, const SimOptions& options, uint64_t seed,
                                        int threads, const ProgressFn& progress) {
  if (auto why = options.Check(); !why.empty()) throw UsageError(why);
  if (auto why = gripper.Check(); !why.empty()) throw UsageError("gripper " + gripper.name + ": " + why);
  const double force = options.GripForce(gripper);
  if (force < gripper.force_min_n || force > gripper.force_max_n)
    throw UsageError("force_n " + std::to_string(force) + " is outside the gripper's force range");
  std::vector<TrialResult> results(grasps.size());
  std::atomic<size_t> done{0};
  ParallelFor(grasps.size(), threads, [&](size_t i) {
    results[i] = SimulateGrasp(object, grasps[i].T_obj_grasp, gripper, options, seed, i);
    Report(progress, ++done, grasps.size(), "sim");
  });
  return results;
}

nlohmann::json SimResultsToJson(const std::vector<TrialResult>& results, const SimObject& object,
                                const GripperModel& gripper, const SimOptions& options, uint64_t seed) {
  nlohmann::json j;
  j["results"] = nlohmann::json::array();
  std::map<std::string, int> reasons;
  int successes = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    j["results"].push_back({{"index", i}, {"success", r.success}, {"lifted_m", r.lifted_m}, {"slip_m", r.slip_m},
                            {"reason", r.reason}, {"width_m", r.width_m}});
    successes += r.success;
    if (!r.success) ++reasons[r.reason];
  }
  j["summary"] = {{"trials", results.size()},
                  {"successes", successes},
                  {"success_rate", results.empty() ? 0.0 : double(successes) / results.size()},
                  {"reasons", reasons}};
  nlohmann::json opts = nlohmann::json::object();
  for (const auto& info : DescribeOptions(options)) opts[info.key] = info.value;
  j["settings"] = {{"engine", "bullet " + std::to_string(BT_BULLET_VERSION)},
                   {"collision", NameOf(kObjectCollisionNames, object.collision)},
                   {"convex_parts", object.convex_parts.size()},
                   {"convexity", object.convexity},
                   {"mass_kg", object.mass.mass_kg},
                   {"mass_from_hull", !object.watertight_mass},
                   {"gripper", gripper.name},
                   {"force_n", options.GripForce(gripper)},
                   {"pad_friction", gripper.friction},
                   {"seed", seed},
                   {"options", opts}};
  return j;
}

}  // namespace gf
