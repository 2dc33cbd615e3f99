// The gripper as a wireframe over an image: the labels' contact sheet and the dataset report draw
// grasps with it.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>

#include "core/camera.h"
#include "gripper/gripper.h"

namespace gf {

/// Draws the gripper's boxes (GripperBoxes at `width_m`) at `T_cam_grasp` into `bgr`, projected with
/// `cam` and then scaled by `scale` (an image smaller than the camera's), with a red dot at the grasp
/// point. Parts are coloured pad green, finger orange, palm blue unless `colour` gives one colour for
/// all. Edges with an end closer than 1 cm to the camera are left out.
void DrawGripper(cv::Mat* bgr, const PinholeCamera& cam, const Eigen::Isometry3d& T_cam_grasp,
                 const GripperModel& gripper, double width_m, double scale,
                 const std::optional<cv::Scalar>& colour = std::nullopt, int thickness = 1);

/// A light mark for many grasps on one image: the closing segment between the pads (tool y, `width_m`
/// long) and the approach stem (tool -z, `stem_m` long) ending at the grasp point.
void DrawGraspMark(cv::Mat* bgr, const PinholeCamera& cam, const Eigen::Isometry3d& T_cam_grasp, double width_m,
                   double stem_m, const cv::Scalar& colour, int thickness = 1);

}  // namespace gf
