// Wrench-space grasp metrics (internal to lib/grasps, Eigen only in the interface).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace gf {

using Wrench = Eigen::Matrix<double, 6, 1>;

struct WrenchQuality {
  int rank = 0;
  bool force_closure = false;
  double epsilon = 0;  ///< distance from the origin to the hull's nearest facet (0 when outside)
  double volume = 0;   ///< hull volume (0 unless asked for)
};

/// Hull of the primitive wrenches (L1 Ferrari-Canny): rank check first, then qhull "Q0 Qt" (joggled
/// "QJ" only if that hits a precision error). Thread-safe (reentrant qhull). The volume (qhull's
/// facet areas) was a tenth of planning and only the written grasps report it: `with_volume` = false
/// skips it for the search's candidates.
WrenchQuality EvaluateWrenches(const std::vector<Wrench>& wrenches, bool with_volume = true);

/// Primitive wrenches of one soft-finger contact: `cone_edges` friction-cone edges (unit normal force)
/// and the normal force with +- torsional friction; torques about `center` divided by `radius_m`.
std::vector<Wrench> SoftFingerWrenches(const Eigen::Vector3d& p, const Eigen::Vector3d& inward_normal,
                                       const Eigen::Vector3d& center, double radius_m, double mu,
                                       int cone_edges, double torsion_m);

/// Convex hull of the points (qhull): outward face planes (n, offset: n.x + offset <= 0 inside) and
/// vertices. False when qhull fails (flat or too few points).
bool ConvexHull3(const Eigen::MatrixX3d& V, std::vector<Eigen::Vector4d>* planes, std::vector<Eigen::Vector3d>* vertices);

}  // namespace gf
