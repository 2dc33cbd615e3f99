// Exact box-triangle overlap (separating axes) and clipping, for the gripper's boxes against mesh
// triangles (internal to lib/grasps).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace gf {

/// Whether the triangle (a, b, c), given in the box's frame, overlaps the closed box |x_i| <= h_i.
/// Akenine-Moller's 13-axis test.
inline bool TriangleOverlapsBox(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
                         const Eigen::Vector3d& h) {
  // Box axes.
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({v0[i], v1[i], v2[i]}), hi = std::max({v0[i], v1[i], v2[i]});
    if (lo > h[i] || hi < -h[i]) return false;
  }
  const Eigen::Vector3d e[3] = {v1 - v0, v2 - v1, v0 - v2};
  // Triangle normal.
  const Eigen::Vector3d n = e[0].cross(v2 - v0);
  {
    const double d = n.dot(v0);
    const double r = h.dot(n.cwiseAbs());
    if (std::abs(d) > r) return false;
  }
  // Edge x box-axis cross products.
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
      axis[k] = 1;
      axis = axis.cross(e[i]);
      if (axis.squaredNorm() < 1e-30) continue;
      const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
      const double r = h.dot(axis.cwiseAbs());
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  return true;
}

/// Area and area centroid of the part of the triangle (box frame) inside the box (Sutherland-Hodgman
/// against the six faces). Returns the area; `centroid` is set when it is > 0.
double ClipTriangleToBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& h, Eigen::Vector3d* centroid);

}  // namespace gf
