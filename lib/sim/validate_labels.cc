#include "sim/validate_labels.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>

#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/transform.h"

namespace fs = std::filesystem;

namespace gf {

void ValidateLabelsOptions::Serialize(OptionsVisitor* v) {
  v->Visit("sim", &sim, "the simulation of each label (as graspforge sim)");
  v->Visit("pose_tolerance_m", &pose_tolerance_m, "labels of one object whose grasp differs by more are bugs (m)", Above(0));
  v->Visit("pose_tolerance_deg", &pose_tolerance_deg, "same for rotation (deg)", Above(0));
}

std::string ValidateLabelsOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  return sim.Check();
}

namespace {

/// One simulated grasp, shared by the samples within the pose tolerance of it.
struct Trial {
  std::string object, gripper;
  Eigen::Isometry3d T_obj_grasp;
  std::optional<Eigen::Matrix3d> R_world_obj;  // gravity tilted against the object frame
  TrialResult result;
};

/// The sample's grasp against its object's reference grasp (the recorded exemplar pose, else the
/// first sample's); `reference` gains the object's on its first sample.
LabelCheck CheckPose(const LabelSample& s, const Eigen::Isometry3d& T_obj_grasp, const ValidateLabelsOptions& options,
                     std::map<std::string, Eigen::Isometry3d>* reference) {
  if (!reference->count(s.object)) (*reference)[s.object] = s.T_obj_grasp ? *s.T_obj_grasp : T_obj_grasp;
  const Eigen::Isometry3d& T_obj_grasp_ref = (*reference)[s.object];
  LabelCheck c;
  c.id = s.id;
  c.object = s.object;
  c.pose_error_m = (T_obj_grasp.translation() - T_obj_grasp_ref.translation()).norm();
  c.pose_error_deg = RotationAngle(T_obj_grasp.linear(), T_obj_grasp_ref.linear()) * 180 / M_PI;
  c.pose_outlier = c.pose_error_m > options.pose_tolerance_m || c.pose_error_deg > options.pose_tolerance_deg;
  return c;
}

/// The object's orientation in the robot frame where the sample carries T_robot_cam and it tilts the
/// object by more than a degree; none otherwise (a turn about the vertical leaves the physics as it is).
std::optional<Eigen::Matrix3d> GravityTilt(const LabelSample& s) {
  if (!s.T_robot_cam) return std::nullopt;
  const Eigen::Matrix3d R_robot_obj = (*s.T_robot_cam * s.T_cam_obj).linear();
  if (std::acos(std::clamp(R_robot_obj.row(2).dot(Eigen::RowVector3d::UnitZ()), -1.0, 1.0)) > M_PI / 180)
    return R_robot_obj;
  return std::nullopt;
}

/// The earlier trial (same object, gripper and gravity) within half the pose tolerance of the
/// sample's grasp, else a new one; returns its index.
size_t FindOrAddTrial(const LabelSample& s, const Eigen::Isometry3d& T_obj_grasp,
                      const std::optional<Eigen::Matrix3d>& R_world_obj, const ValidateLabelsOptions& options,
                      std::vector<Trial>* trials) {
  const double tol_rad = options.pose_tolerance_deg * M_PI / 180;
  size_t t = 0;
  for (; t < trials->size(); ++t) {
    const Trial& tr = (*trials)[t];
    if (tr.object != s.object || tr.gripper != s.gripper || tr.R_world_obj.has_value() != R_world_obj.has_value())
      continue;
    if (R_world_obj && RotationAngle(*tr.R_world_obj, *R_world_obj) > M_PI / 180) continue;
    if ((tr.T_obj_grasp.translation() - T_obj_grasp.translation()).norm() <= 0.5 * options.pose_tolerance_m &&
        RotationAngle(tr.T_obj_grasp.linear(), T_obj_grasp.linear()) <= 0.5 * tol_rad)
      break;
  }
  if (t == trials->size()) trials->push_back({s.object, s.gripper, T_obj_grasp, R_world_obj, {}});
  return t;
}

/// Simulates one trial. One generator per object: identical labels get identical trials.
TrialResult RunTrial(const Trial& tr, const std::map<std::string, SimObject>& objects, const GripperModel& gripper,
                     const ValidateLabelsOptions& options, uint64_t seed) {
  const uint64_t id = HashString(tr.object);
  if (!tr.R_world_obj) return SimulateGrasp(objects.at(tr.object), tr.T_obj_grasp, gripper, options.sim, seed, id);
  // Gravity along -z of the robot: simulate the object turned into the robot's orientation.
  const SimObject& base = objects.at(tr.object);
  TriMesh turned = base.mesh;
  Eigen::Isometry3d T_world_obj = Eigen::Isometry3d::Identity();
  T_world_obj.linear() = *tr.R_world_obj;
  turned.Transform(T_world_obj);
  SimObjectOptions oo = options.sim.object;
  oo.mass_kg = base.mass.mass_kg;
  const SimObject object = MakeSimObject(turned, oo);
  return SimulateGrasp(object, T_world_obj * tr.T_obj_grasp, gripper, options.sim, seed, id);
}

/// Each sample's outcome from its trial, and the per-object summaries (by name).
void Summarise(const std::vector<Trial>& trials, const std::vector<size_t>& trial_of, ValidateLabelsResult* result) {
  std::map<std::string, ObjectLabelSummary> summary;
  std::map<std::string, std::map<bool, size_t>> outcomes;
  for (size_t t = 0; t < trials.size(); ++t) ++summary[trials[t].object].trials;
  for (size_t i = 0; i < result->samples.size(); ++i) {
    LabelCheck& c = result->samples[i];
    const TrialResult& r = trials[trial_of[i]].result;
    c.success = r.success;
    c.reason = r.reason;
    ObjectLabelSummary& o = summary[c.object];
    o.object = c.object;
    ++o.samples;
    o.successes += c.success;
    o.pose_outliers += c.pose_outlier;
    ++outcomes[c.object][c.success];
  }
  for (auto& [name, o] : summary) {
    o.consistent = o.pose_outliers == 0 && outcomes[name].size() == 1;
    result->consistent &= o.consistent;
    result->objects.push_back(o);
  }
}

}  // namespace

ValidateLabelsResult ValidateLabels(const std::vector<LabelSample>& samples,
                                    const std::map<std::string, SimObject>& objects,
                                    const std::map<std::string, GripperModel>& grippers,
                                    const ValidateLabelsOptions& options, uint64_t seed, int threads,
                                    const ProgressFn& progress) {
  if (auto why = options.Check(); !why.empty()) throw UsageError(why);
  ValidateLabelsResult result;
  std::map<std::string, Eigen::Isometry3d> reference;
  std::vector<Trial> trials;
  std::vector<size_t> trial_of(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const LabelSample& s = samples[i];
    if (!objects.count(s.object)) throw InputError(s.path_of(s.mesh), "no mesh for object '" + s.object + "'");
    if (!grippers.count(s.gripper)) throw ValueError("no gripper '" + s.gripper + "' given for sample " + s.id);
    const Eigen::Isometry3d T_obj_grasp = s.T_cam_obj.inverse() * s.T_cam_grasp;
    result.samples.push_back(CheckPose(s, T_obj_grasp, options, &reference));
    trial_of[i] = FindOrAddTrial(s, T_obj_grasp, GravityTilt(s), options, &trials);
  }
  std::atomic<size_t> done{0};
  ParallelFor(trials.size(), threads, [&](size_t t) {
    trials[t].result = RunTrial(trials[t], objects, grippers.at(trials[t].gripper), options, seed);
    Report(progress, ++done, trials.size(), "validate-labels");
  });
  Summarise(trials, trial_of, &result);
  return result;
}

}  // namespace gf
