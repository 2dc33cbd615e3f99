// Refinement of a grasp proposal by snapping onto a point cloud (the paper's last step) and the
// proposals that need no network (naive baseline).
//
// The paper: "the grasp point of the proposed grasp is moved to the nearest point of the [aligned]
// point cloud", orientation unchanged. The grasp point is the gripper's (`grasp_point_m` in its
// YAML): the point between the pads that should lie on the object's surface. That is
// `method = "nearest"`.
//
// `method = "center"` (beyond the paper) also moves by a translation only, in two named steps:
//  1. Centre along the closing axis between the object's two sides, but only where both are observed:
//     on each side, the outermost points between the fingers (the pads' width in x, the whole stroke in
//     y, from the palm to the fingertips) whose surface normals face that pad, or face the palm where
//     the camera saw empty space just beyond them (the edge of a top face, over a side the camera
//     cannot see; at a grazing view such an "edge" is the near face's rim). A single camera rarely sees both faces a
//     grasp closes on; centring on whatever is outermost pulled the grasp toward the camera and a pad
//     into the object.
//  2. Slide along the approach axis until the grasp point lies on the surface between the pads nearest
//     the palm, when the pads reach less far over it than the grasp point says (too shallow) or the
//     palm would touch it (too deep): the depth error of a proposal, which nearest-point snapping fixes
//     too, without its sideways pull toward whichever face happens to be nearest. The grasp point is
//     the least reach: a planned grasp reaching further stays where it is.
// Where the jaws would close on nothing (a proposal far from the object) both methods fall back to the
// paper's nearest-point snap.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "core/options.h"
#include "gripper/gripper.h"
#include "runtime/weights.h"  // RgbdImage

namespace gf {

/// How a snapping refinement moves the grasp (SnapOptions::method).
enum class SnapMethod { kCenter, kNearest };
inline constexpr EnumNames<SnapMethod, 2> kSnapMethodNames{{{SnapMethod::kCenter, "center"},
                                                             {SnapMethod::kNearest, "nearest"}}};

struct SnapOptions {
  /// "center" (observed contacts, then depth; the default: see docs/reproduce.md for the measured
  /// comparison) or "nearest" (the paper: the grasp point to its nearest cloud point).
  SnapMethod method = SnapMethod::kCenter;
  int min_side_points = 3;        ///< center: observed contact points needed on each side, >= 1
  double region_slack_m = 0.002;  ///< widens the pads' region in x and z (m), >= 0
  double contact_band_m = 0.002;  ///< center: points this close to a side's extreme belong to its contact (m), > 0
  /// center: a contact point's outward normal must face its pad: n . (pad direction) >= this, in [0, 1].
  double contact_normal_min = 0.5;
  /// center: a side that is only the edge of a face toward the palm counts when the camera saw empty
  /// space this far beyond it (a depth reading behind the probe by as much) (m), > 0.
  double edge_probe_m = 0.005;
  double min_width_m = 0.004;     ///< center: contacts closer than this are one surface, not two (m), >= 0
  /// center, on a cloud that is part measured, part predicted (SnapGraspMeasuredFirst, the srnet
  /// refinements): a side's contact comes from the measured points where they show one (false: from
  /// the two clouds as one, as before; docs/runtime.md has both measured).
  bool measured_first = true;
  /// center: a grasp whose surface lies closer than this to the palm's face moves back (m), >= 0.
  double palm_clearance_m = 0.005;
  // srnet+orient: rotations about the approach axis and tilts, adopted only when clearly better.
  double orient_yaw_range_deg = 90;  ///< yaws tried in [-range, +range] about the approach axis
  int orient_yaw_steps = 13;         ///< number of yaws, >= 1
  double orient_tilt_deg = 10;       ///< tilts tried about the tool x and y axes: -t, 0, +t
  double orient_change_penalty = 0.05;  ///< score penalty per radian of rotation change, >= 0
  /// The snapped grasp is kept when it is collision-free and its contact quality on the reconstruction
  /// (antipodal score x the pads' coverage by the contact faces) reaches this, in [0, 1].
  double orient_keep_antipodal = 0.9;
  /// A rotation replaces the snapped grasp only when its score beats the snapped grasp's by this, >= 0.
  double orient_min_gain = 0.3;
  double orient_clearance_m = 0.005;  ///< jaw opening beyond the contacts for the collision test (m), >= 0
  /// With the depth image: a rotation is not adopted when more of the gripper's boxes (jaws just open
  /// around the contacts) lie where the camera did not see empty space than the snapped grasp's, a box
  /// counting as seen empty when the rays through its corners and centre met the object no nearer than
  /// `edge_probe_m` in front of them, or missed it. Only the reconstruction vouches for such space.
  bool orient_seen_empty = true;

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct SnapResult {
  Eigen::Isometry3d T_cam_grasp = Eigen::Isometry3d::Identity();
  double moved_m = 0;       ///< translation of the grasp point
  double rotated_rad = 0;   ///< rotation change (srnet+orient only)
  /// "center" (both contacts observed), "center depth" (depth only: one side unobserved), "nearest",
  /// "orient" (a rotation adopted) or "orient kept" (the snapped grasp kept).
  std::string how;
  double width_m = 0;       ///< distance between the contacts when found
  double antipodal = 0;     ///< mean |n . closing axis| at the contacts on the reconstruction (orient)
};

/// Snaps `T_cam_grasp` (tool frame) onto `cloud_cam` (n x 3, camera frame) by `options.method`.
/// `viewpoint_cam`: where the cloud was seen from (the camera origin for a visible cloud), so that
/// normals point outward; none for a whole-object cloud (normals away from its centroid).
/// @throws WorkError for an empty cloud.
/// `image`: the depth image the cloud's measured part came from; it confirms a side that is only the
/// edge of a face toward the palm (without it such an edge never counts as a side).
SnapResult SnapGrasp(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& cloud_cam,
                     const GripperModel& gripper, const SnapOptions& options,
                     const std::optional<Eigen::Vector3d>& viewpoint_cam = std::nullopt,
                     const RgbdImage* image = nullptr);

/// SnapGrasp onto a cloud that is part measured, part predicted: `measured_cam` (the visible cloud,
/// seen from the camera's origin) and `predicted_cam` (a reconstruction's points the camera could not
/// see). With `method = "center"` each side's contact comes from the measured points where they show
/// one; the prediction stands in only for a side the camera did not see. The depth step and the
/// paper's nearest-point snap use both.
SnapResult SnapGraspMeasuredFirst(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& measured_cam,
                                  const Eigen::MatrixX3d& predicted_cam, const GripperModel& gripper,
                                  const SnapOptions& options, const RgbdImage* image = nullptr);

/// srnet+orient (the paper's future work, made safe): snaps, then searches rotations about the approach
/// axis and small tilts for a more antipodal placement of the pads on the reconstruction
/// (`recon_cam`, outward unit normals `recon_normals_cam`). A rotation is adopted only when it is
/// collision-free against the reconstruction and the visible cloud (`visible_cam`) and its score beats
/// the snapped grasp's by `orient_min_gain`; a collision-free snapped grasp with an antipodal score of
/// `orient_keep_antipodal` is kept as it is. `measured_first`: each snap takes a side's contact from
/// `visible_cam` where it shows one (SnapGraspMeasuredFirst; `recon_cam` then holds the visible cloud too).
/// `image` (the depth image the visible cloud came from): with `orient_seen_empty`, a rotation must not
/// put more of the gripper in space the camera did not see empty than the snapped grasp does.
SnapResult SnapGraspOriented(const Eigen::Isometry3d& T_cam_grasp, const Eigen::MatrixX3d& recon_cam,
                             const Eigen::MatrixX3d& recon_normals_cam, const Eigen::MatrixX3d& visible_cam,
                             const GripperModel& gripper, const SnapOptions& options, bool measured_first = false,
                             const RgbdImage* image = nullptr);

/// The Naive proposal: `height_m` above the table at the visible centroid (projected on the table) with a
/// uniform +-offset_m offset in the table plane, approach straight down, jaws closing across the minor
/// axis of the visible cloud in the table plane.
Eigen::Isometry3d NaiveProposal(const Eigen::MatrixX3d& visible_cam, const Eigen::Isometry3d& T_cam_table,
                                double height_m, double offset_m, uint64_t seed);

}  // namespace gf
