// Internal to gf_fuse: multi-view ICP refinement of each camera's T_table_cam.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "fuse/fuse.h"

namespace gf {

struct RefineView {
  int camera = 0;
  cv::Rect roi;
  cv::Mat depth;  ///< CV_32F metres inside roi, 0 = none
};

struct PoseRefinement {
  std::vector<Eigen::Isometry3d> corrections;  ///< per camera, applied as correction * T_table_cam
  double rmse_before_m = 0;
  double rmse_after_m = 0;
};

/// Aligns every camera's points (all its frames at once, each through its own turntable angle) to the
/// other cameras' by point-to-plane ICP (PCL), a few rounds; camera 0 stays fixed (the object frame is
/// defined by the calibration). The RMS is the point-to-plane residual between cameras.
PoseRefinement RefineCameraPoses(const Capture& capture, const std::vector<RefineView>& views,
                                 const FuseOptions& options, int threads);

}  // namespace gf
