// Exact box-triangle overlap (separating axes) and clipping, for the gripper's boxes against mesh
// triangles (internal to lib/grasps).
#pragma once

#include <Eigen/Core>

namespace gf {

/// Whether the triangle (a, b, c), given in the box's frame, overlaps the closed box |x_i| <= h_i.
/// Akenine-Moller's 13-axis test.
bool TriangleOverlapsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& h);

/// Area and area centroid of the part of the triangle (box frame) inside the box (Sutherland-Hodgman
/// against the six faces). Returns the area; `centroid` is set when it is > 0.
double ClipTriangleToBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& h, Eigen::Vector3d* centroid);

}  // namespace gf
