// The grasp frame (DESIGN.md: origin between the pads, +z approach, +y closing): a parallel-jaw grasp
// and the same grasp turned half way about its approach axis close the same two pads on the same
// places, so they are one grasp.
#pragma once

#include <Eigen/Core>

namespace gf {

/// The rotation angle (rad, [0, pi]) between two grasp orientations R_a_grasp1 and R_a_grasp2 (in one
/// frame a), up to the half turn about the approach axis: min(angle(R1, R2), angle(R1 * Rz(pi), R2)).
double GraspRotationDistance(const Eigen::Matrix3d& R_a_grasp1, const Eigen::Matrix3d& R_a_grasp2);

}  // namespace gf
