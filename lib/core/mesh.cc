#include "core/mesh.h"

namespace gf {

Eigen::AlignedBox3d TriMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (Eigen::Index i = 0; i < V.rows(); ++i) box.extend(vertex(i));
  return box;
}

double TriMesh::Area() const {
  double a = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d p0 = vertex(F(f, 0)), p1 = vertex(F(f, 1)), p2 = vertex(F(f, 2));
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

double TriMesh::SignedVolume() const {
  double v = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    v += vertex(F(f, 0)).dot(vertex(F(f, 1)).cross(vertex(F(f, 2)))) / 6.0;
  }
  return v;
}

void TriMesh::Transform(const Eigen::Isometry3d& T) {
  for (Eigen::Index i = 0; i < V.rows(); ++i) V.row(i) = (T * vertex(i)).transpose();
}

}  // namespace gf
