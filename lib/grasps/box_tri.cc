#include "grasps/box_tri.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace gf {

bool TriangleOverlapsBox(const Eigen::Vector3d& v0, const Eigen::Vector3d& v1, const Eigen::Vector3d& v2,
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
