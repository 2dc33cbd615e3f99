#include "core/grasp_frame.h"

#include <algorithm>
#include <cmath>

#include "core/transform.h"

namespace gf {

double GraspRotationDistance(const Eigen::Matrix3d& R_a_grasp1, const Eigen::Matrix3d& R_a_grasp2) {
  return std::min(RotationAngle(R_a_grasp1, R_a_grasp2), RotationAngle(R_a_grasp1 * RotZ(M_PI).linear(), R_a_grasp2));
}

}  // namespace gf
