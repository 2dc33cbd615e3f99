// Placing an object-frame point cloud (SRNet's reconstruction or the library mesh) in the camera frame
// by registering it to the visible cloud (back-projected masked depth). PCL does the kd-trees, normals
// and point-to-plane ICP inside align.cc.
//
// The paper found ICP from a centroid guess slow and brittle when little of the object is visible. Here
// the global initialisation tries many candidate rotations (yaws about the table normal when the table
// is known, since objects stand on it; otherwise the principal axes of both clouds with all their
// sign/order ambiguities), runs a short ICP from each, and scores each result by how well the visible
// points fit and by visibility: model points that would be seen in front of the measured depth, or
// where the camera sees no object, count against the candidate.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "core/camera.h"
#include "core/options.h"
#include "runtime/weights.h"

namespace gf {

/// The initial estimate of an alignment (AlignOptions::init).
enum class AlignInit { kGlobal, kCentroid };
inline constexpr EnumNames<AlignInit, 2> kAlignInitNames{{{AlignInit::kGlobal, "global"},
                                                           {AlignInit::kCentroid, "centroid"}}};

struct AlignOptions {
  /// "global" (candidates + visibility scoring, then ICP) or "centroid" (one ICP from the centroid
  /// guess, the paper's baseline).
  AlignInit init = AlignInit::kGlobal;
  double voxel_m = 0.003;         ///< voxel grid applied to the visible cloud before ICP (m), >= 0
  double max_correspondence_m = 0.02;  ///< ICP correspondence distance (m), > 0
  int icp_iterations = 15;        ///< ICP iterations of the final refinement, > 0
  int coarse_iterations = 10;     ///< ICP iterations per candidate, > 0
  int yaw_candidates = 8;         ///< yaws tried when the table normal is known, >= 1
  int refine_best = 2;            ///< candidates refined fully, >= 1
  int coarse_points = 150;        ///< visible points used per candidate, >= 10
  int max_points = 400;           ///< visible points used by the final ICP, >= 10
  double inlier_m = 0.004;        ///< a visible point within this of the model fits (m), > 0
  double free_space_margin_m = 0.006;  ///< model points this far in front of the measured depth violate it
  double visibility_weight = 1.0;  ///< weight of the visibility violations in the score, >= 0
  bool final_point_to_plane = true;  ///< the final ICP minimises point-to-plane distances

  void Serialize(OptionsVisitor* v);
  std::string Check() const;
};

struct AlignResult {
  Eigen::Isometry3d T_cam_obj = Eigen::Isometry3d::Identity();
  double fitness = 0;        ///< fraction of visible points within inlier_m of the placed model
  double rmse_m = 0;         ///< RMS distance of those inliers
  double violation = 0;      ///< fraction of the model's camera-facing points violating free space
  int candidates = 0;        ///< initial guesses tried
  double seconds = 0;
};

/// The table in the camera frame, when known (turntable rig or a labels sample): the object frame's
/// z axis is the table normal and its origin lies on the table plane.
struct TablePrior {
  Eigen::Isometry3d T_cam_table = Eigen::Isometry3d::Identity();
};

/// The visible cloud (camera frame, metres) of masked pixels with a depth reading, every `stride` pixel.
Eigen::MatrixX3d VisibleCloud(const RgbdImage& image, int stride = 1);

/// Registers `model_obj` (n x 3, object frame) to `visible_cam` (m x 3). `image` (optional) enables the
/// visibility score. @throws WorkError when either cloud has fewer than 10 points.
AlignResult AlignToVisible(const Eigen::MatrixX3d& model_obj, const Eigen::MatrixX3d& visible_cam,
                           const AlignOptions& options, const std::optional<TablePrior>& table = std::nullopt,
                           const RgbdImage* image = nullptr);

/// Point-to-point ICP (PCL) of `source` onto `target` from `T_target_source`; the refined transform.
Eigen::Isometry3d RefineByIcp(const Eigen::MatrixX3d& source, const Eigen::MatrixX3d& target,
                              const Eigen::Isometry3d& T_target_source, int iterations = 30,
                              double max_correspondence_m = 0.01);

/// The principal axes of `points` (columns, by ascending variance) and, in `centroid`, their mean.
Eigen::Matrix3d PrincipalAxes(const Eigen::MatrixX3d& points, Eigen::Vector3d* centroid);

/// Per-point unit normals (PCL, k nearest neighbours), signs pointing away from the cloud's centroid.
Eigen::MatrixX3d EstimateNormals(const Eigen::MatrixX3d& points, int k = 12);

/// Nearest-neighbour queries on a fixed cloud (PCL kd-tree).
class PointIndex {
 public:
  explicit PointIndex(const Eigen::MatrixX3d& points);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  /// Index of the point nearest to `p` and its squared distance.
  int Nearest(const Eigen::Vector3d& p, double* sq_dist = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gf
