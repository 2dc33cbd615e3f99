#include "gripper/gripper_drawing.h"

#include <opencv2/imgproc.hpp>
#include <vector>

namespace gf {

void DrawGripper(cv::Mat* bgr, const PinholeCamera& cam, const Eigen::Isometry3d& T_cam_grasp,
                 const GripperModel& gripper, double width_m, double scale, const std::optional<cv::Scalar>& colour,
                 int thickness) {
  for (const auto& box : GripperBoxes(gripper, width_m)) {
    std::vector<Eigen::Vector3d> corners;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
      corners.push_back(T_cam_grasp * (box.T_grasp_box * box.half_extents_m.cwiseProduct(s)));
    }
    const cv::Scalar part_colour = box.part == GripperBox::Part::kPad      ? cv::Scalar(0, 255, 0)
                                   : box.part == GripperBox::Part::kFinger ? cv::Scalar(0, 200, 255)
                                                                           : cv::Scalar(255, 160, 0);
    for (int i = 0; i < 8; ++i)
      for (int bit : {1, 2, 4}) {
        const int j = i | bit;
        if (j == i) continue;
        if (corners[i].z() < 0.01 || corners[j].z() < 0.01) continue;
        const Eigen::Vector2d a = cam.Project(corners[i]) * scale, b = cam.Project(corners[j]) * scale;
        cv::line(*bgr, cv::Point2d(a.x(), a.y()), cv::Point2d(b.x(), b.y()), colour.value_or(part_colour), thickness,
                 cv::LINE_AA);
      }
  }
  const Eigen::Vector3d p = T_cam_grasp.translation();
  if (p.z() > 0.01) {
    const Eigen::Vector2d t = cam.Project(p) * scale;
    cv::circle(*bgr, cv::Point2d(t.x(), t.y()), 2 + thickness, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
  }
}

void DrawGraspMark(cv::Mat* bgr, const PinholeCamera& cam, const Eigen::Isometry3d& T_cam_grasp, double width_m,
                   double stem_m, const cv::Scalar& colour, int thickness) {
  const Eigen::Vector3d a = T_cam_grasp * Eigen::Vector3d(0, -width_m / 2, 0),
                        b = T_cam_grasp * Eigen::Vector3d(0, width_m / 2, 0), o = T_cam_grasp.translation(),
                        s = T_cam_grasp * Eigen::Vector3d(0, 0, -stem_m);
  auto line = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
    if (p.z() < 0.01 || q.z() < 0.01) return;
    const Eigen::Vector2d u = cam.Project(p), v = cam.Project(q);
    cv::line(*bgr, cv::Point2d(u.x(), u.y()), cv::Point2d(v.x(), v.y()), colour, thickness, cv::LINE_AA);
  };
  line(a, b);
  line(o, s);
}

}  // namespace gf
