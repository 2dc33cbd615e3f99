// Label validation by simulation: every sample of a labels manifest (docs/formats.md) is executed
// in the simulator. A sample's object pose T_cam_obj and grasp T_cam_grasp give the grasp in the
// object frame, T_obj_grasp = T_cam_obj^-1 * T_cam_grasp; gravity is -z of the object (turntable)
// frame, or -z of the robot frame where the sample carries T_robot_cam. Every label of one object
// derives from one exemplar, so any disagreement between its samples (in pose or in outcome) is a
// bug in the labels.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "io/manifest.h"  // LabelSample, ReadLabelManifest
#include "sim/sim.h"

namespace gf {

struct ValidateLabelsOptions {
  SimOptions sim;
  /// Samples whose T_obj_grasp differs from the object's reference (the recorded exemplar pose, else
  /// the first sample's) by more than this are label bugs (m, deg).
  double pose_tolerance_m = 0.001;
  double pose_tolerance_deg = 0.5;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct LabelCheck {
  std::string id, object;
  bool success = false;
  std::string reason;          ///< the trial's failure reason
  double pose_error_m = 0;     ///< |T_obj_grasp - reference| translation
  double pose_error_deg = 0;   ///< rotation
  bool pose_outlier = false;
};

struct ObjectLabelSummary {
  std::string object;
  size_t samples = 0, successes = 0, pose_outliers = 0, trials = 0;
  bool consistent = true;  ///< every sample agrees (same outcome, same pose)
};

struct ValidateLabelsResult {
  std::vector<LabelCheck> samples;          ///< manifest order
  std::vector<ObjectLabelSummary> objects;  ///< by name
  bool consistent = true;
};

/// Simulates each distinct grasp (samples within the pose tolerance of each other share one trial,
/// with the same generator per object, so identical labels cannot disagree by chance).
/// `objects` maps an object name to its SimObject (object frame, z up); `grippers` maps the
/// samples' gripper names ("" for none given) to models. @throws InputError naming the sample's
/// mesh for a sample whose object is missing from `objects`, ValueError for one whose gripper is
/// missing from `grippers`.
ValidateLabelsResult ValidateLabels(const std::vector<LabelSample>& samples,
                                    const std::map<std::string, SimObject>& objects,
                                    const std::map<std::string, GripperModel>& grippers,
                                    const ValidateLabelsOptions& options, uint64_t seed = 0, int threads = 0,
                                    const ProgressFn& progress = {});

}  // namespace gf
