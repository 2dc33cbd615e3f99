// A region of the object where a category rule wants its grasp (lib/exemplar resolves it on each
// object), and how far a grasp misses it. Header-only: the exemplar stage judges its choice with the
// same figures without linking the planner.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>

namespace gf {

/// The tool point within radius_m of point_obj, the approach (+z of the tool) within angle_deg of
/// approach_obj and, where given, the closing axis (+y of the tool) within angle_deg of closing_obj,
/// its sign ignored (a parallel jaw turned half a turn is the same grasp). Object frame.
struct GraspTarget {
  Eigen::Vector3d point_obj = Eigen::Vector3d::Zero();
  Eigen::Vector3d approach_obj = -Eigen::Vector3d::UnitZ();  ///< unit
  std::optional<Eigen::Vector3d> closing_obj;                ///< unit
  double radius_m = 0.01;
  double angle_deg = 20;
};

struct TargetMiss {
  double distance_m = 0;
  double approach_deg = 0;
  double closing_deg = 0;  ///< 0 when the target gives no closing axis
  bool in_region = false;
};

inline TargetMiss MeasureTargetMiss(const GraspTarget& target, const Eigen::Isometry3d& T_obj_grasp) {
  constexpr double kDeg = M_PI / 180.0;
  const Eigen::Matrix3d R = T_obj_grasp.linear();
  TargetMiss m;
  m.distance_m = (T_obj_grasp.translation() - target.point_obj).norm();
  m.approach_deg = std::acos(std::clamp(R.col(2).dot(target.approach_obj.normalized()), -1.0, 1.0)) / kDeg;
  if (target.closing_obj)
    m.closing_deg = std::acos(std::clamp(std::abs(R.col(1).dot(target.closing_obj->normalized())), 0.0, 1.0)) / kDeg;
  m.in_region = m.distance_m <= target.radius_m && m.approach_deg <= target.angle_deg && m.closing_deg <= target.angle_deg;
  return m;
}

}  // namespace gf
