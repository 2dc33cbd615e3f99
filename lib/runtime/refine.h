// Refinement of a grasp proposal by snapping onto a point cloud (the paper's last step) and the
// proposals that need no network (naive baseline).
//
// Snapping as the paper: the grasp moves by a translation only, orientation unchanged. Where the
// closing region of the jaws (the pads' extent in x and z around the grasp point, the whole stroke in y)
// holds cloud points on both sides, the grasp point moves along the closing axis to the midpoint of the
// outermost points the pads would touch — an exact grasp, centred between its contacts, stays put.
// Otherwise (the jaws would close on nothing, e.g. a proposal far from the object) the grasp point moves
// onto the nearest cloud point (kd-tree), as in the paper.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/options.h"
#include "gripper/gripper.h"

namespace gf {

struct SnapOptions {
  /// The grasp point in the tool frame (m); default the tool origin (midway between the pads).
  Eigen::Vector3d grasp_point_tool = Eigen::Vector3d::Zero();
  int min_side_points = 3;  ///< cloud points needed on each side of the closing region, >= 1
  double region_slack_m = 0.002;  ///< widens the pads' region in x and z (m), >= 0
  // srnet+orient: search of rotations about the approach axis and tilts.
  double orient_yaw_range_deg = 90;  ///< yaws tried in [-range, +range] about the approach axis
  int orient_yaw_steps = 13;         ///< number of yaws, >= 1
  double orient_tilt_deg = 10;       ///< tilts tried about the tool x and y axes: -t, 0, +t
  double orient_change_penalty = 0.05;  ///< score penalty per radian of rotation change, >= 0

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct SnapResult {
  Eigen::Isometry3d T_cam_grasp = Eigen::Isometry3d::Identity();
  double moved_m = 0;       ///< translation of the grasp point
  double rotated_rad = 0;   ///< rotation change (srnet+orient only)
  std::string how;          ///< "contacts", "nearest" or "orient"
  double width_m = 0;       ///< distance between the contacts when found
  double antipodal = 0;     ///< mean |n . closing axis| at the contacts (orient)
};

/// Snaps `T_cam_grasp` onto `cloud_cam` (n x 3, camera frame). @throws WorkError for an empty cloud.
SnapResult SnapGrasp(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                     const GripperModel& gripper, const SnapOptions& options);

/// srnet+orient (the paper's future work): also searches rotations about the approach axis and small
/// tilts for the most antipodal placement of the pads on the cloud with no cloud point inside the
/// fingers or palm, then snaps. `normals_cam` are the cloud's unit normals.
SnapResult SnapGraspOriented(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                             const Eigen::MatrixX3d& normals_cam, const GripperModel& gripper,
                             const SnapOptions& options);

/// The Naive proposal: `height_m` above the table at the visible centroid (projected on the table) with a
/// uniform +-offset_m offset in the table plane, approach straight down, jaws closing across the minor
/// axis of the visible cloud in the table plane.
Eigen::Isometry3d NaiveProposal(const Eigen::MatrixX3d& visible_cam, const Eigen::Isometry3d& T_cam_table,
                                double height_m, double offset_m, uint64_t seed);

}  // namespace gf
