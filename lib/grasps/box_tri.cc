#include "grasps/box_tri.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace gf {

double ClipTriangleToBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& h, Eigen::Vector3d* centroid) {
  // A triangle clipped by six planes has at most 9 vertices; fixed arrays keep this off the heap.
  Eigen::Vector3d buf[2][12];
  int n = 3;
  buf[0][0] = a;
  buf[0][1] = b;
  buf[0][2] = c;
  int cur = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sgn : {1.0, -1.0}) {
      // Keep sgn * x[axis] <= h[axis].
      const Eigen::Vector3d* poly = buf[cur];
      Eigen::Vector3d* next = buf[1 - cur];
      int m = 0;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = poly[i];
        const Eigen::Vector3d& q = poly[(i + 1) % n];
        const double dp = sgn * p[axis] - h[axis], dq = sgn * q[axis] - h[axis];
        if (dp <= 0) next[m++] = p;
        if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) next[m++] = p + (q - p) * (dp / (dp - dq));
      }
      n = m;
      cur = 1 - cur;
      if (n < 3) return 0;
    }
  }
  const Eigen::Vector3d* poly = buf[cur];
  double area = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 1; i + 1 < n; ++i) {
    const double ar = 0.5 * (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]).norm();
    area += ar;
    sum += ar * (poly[0] + poly[i] + poly[i + 1]) / 3.0;
  }
  if (area > 0 && centroid) *centroid = sum / area;
  return area;
}

}  // namespace gf
