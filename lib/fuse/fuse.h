// Fusion of a segmented turntable capture into one oriented point cloud in the object frame: masked
// depth of every frame is integrated into a truncated signed distance grid (TSDF, Curless & Levoy /
// KinectFusion style, projective distances), the zero crossings become the points and the TSDF
// gradient their outward normals (pointing toward the cameras that saw them), then statistical
// outlier removal (PCL). Optionally the cameras' calibration is refined first by multi-view ICP.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"
#include "io/cloud_io.h"
#include "io/capture.h"

namespace gf {

struct FuseOptions {
  /// TSDF voxel edge (m), > 0.
  double voxel_m = 0.002;
  /// Truncation distance (m), >= voxel_m. Smaller than the thinnest wall to be kept (a mug's 5 mm).
  double truncation_m = 0.004;
  /// Observations a voxel needs before its zero crossing becomes a point, > 0.
  double min_weight = 2.0;
  /// Depth readings outside [min_depth_m, max_depth_m] are ignored.
  double min_depth_m = 0.1;
  double max_depth_m = 3.0;
  /// Pixels eroded off each mask's border before fusion (mixed depth at silhouettes), >= 0.
  int mask_erode_px = 0;
  /// Statistical outlier removal: neighbours looked at, and the threshold in standard deviations of
  /// the mean neighbour distance. outlier_neighbors = 0 turns it off.
  int outlier_neighbors = 16;
  double outlier_std_ratio = 2.5;
  /// Multi-view ICP refinement of each camera's T_table_cam (point-to-plane, PCL), off by default.
  bool refine_poses = false;
  int icp_iterations = 20;
  double icp_max_distance_m = 0.008;  ///< correspondences farther apart are ignored
  double icp_sample_m = 0.003;        ///< point spacing of the clouds ICP aligns

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

struct FuseResult {
  OrientedCloud cloud;
  size_t views_used = 0;   ///< frames with a non-empty mask
  size_t views_empty = 0;  ///< frames whose mask is empty (skipped)
  size_t depth_points = 0; ///< masked depth readings integrated
  size_t outliers_removed = 0;
  Eigen::Vector3i grid = Eigen::Vector3i::Zero();  ///< TSDF voxels per axis
  Eigen::AlignedBox3d bounds;  ///< of the cloud, object frame
  /// Pose refinement (when enabled): RMS point-to-plane residual between cameras before and after, and
  /// each camera's correction, applied as T_table_cam' = correction * T_table_cam.
  bool refined = false;
  double icp_rmse_before_m = 0;
  double icp_rmse_after_m = 0;
  std::vector<std::pair<std::string, Eigen::Isometry3d>> camera_corrections;
};

/// Fuses the capture's masked depth (frames[].mask must be set: run segment first). The frames are
/// read twice, a chunk at a time (once for the grid's bounds, once to integrate), so memory does not
/// grow with their number; refine_poses alone holds every frame's masked depth at once.
/// @throws InputError for frames without a mask, missing/unreadable/mis-sized images, or when every
/// mask is empty; WorkError when no surface comes out.
FuseResult FuseCapture(const Capture& capture, const FuseOptions& options, int threads = 0,
                       const ProgressFn& progress = {});

/// For each row of `queries`, the distance to the nearest row of `points` (PCL kd-tree).
std::vector<double> NearestPointDistances(const Eigen::MatrixX3d& queries, const Eigen::MatrixX3d& points,
                                          int threads = 0);

}  // namespace gf
