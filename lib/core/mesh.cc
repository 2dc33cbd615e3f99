#include "core/mesh.h"

#include <cmath>
#include <stdexcept>

#include "core/error.h"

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

MassProperties ComputeMassProperties(const TriMesh& mesh, double density) {
  // Integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx over the volume (Eberly, "Polyhedral Mass
  // Properties (Revisited)").
  double intg[10] = {0};
  auto subexpr = [](double w0, double w1, double w2, double& f1, double& f2, double& f3, double& g0,
                    double& g1, double& g2) {
    const double temp0 = w0 + w1;
    f1 = temp0 + w2;
    const double temp1 = w0 * w0;
    const double temp2 = temp1 + w1 * temp0;
    f2 = temp2 + w2 * f1;
    f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
    g0 = f2 + w0 * (f1 + w0);
    g1 = f2 + w1 * (f1 + w1);
    g2 = f2 + w2 * (f1 + w2);
  };
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d p0 = mesh.vertex(mesh.F(f, 0)), p1 = mesh.vertex(mesh.F(f, 1)),
                          p2 = mesh.vertex(mesh.F(f, 2));
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x, f1y, f2y, f3y, g0y, g1y, g2y, f1z, f2z, f3z, g0z, g1z, g2z;
    subexpr(p0.x(), p1.x(), p2.x(), f1x, f2x, f3x, g0x, g1x, g2x);
    subexpr(p0.y(), p1.y(), p2.y(), f1y, f2y, f3y, g0y, g1y, g2y);
    subexpr(p0.z(), p1.z(), p2.z(), f1z, f2z, f3z, g0z, g1z, g2z);
    intg[0] += d.x() * f1x;
    intg[1] += d.x() * f2x;
    intg[2] += d.y() * f2y;
    intg[3] += d.z() * f2z;
    intg[4] += d.x() * f3x;
    intg[5] += d.y() * f3y;
    intg[6] += d.z() * f3z;
    intg[7] += d.x() * (p0.y() * g0x + p1.y() * g1x + p2.y() * g2x);
    intg[8] += d.y() * (p0.z() * g0y + p1.z() * g1y + p2.z() * g2y);
    intg[9] += d.z() * (p0.x() * g0z + p1.x() * g1z + p2.x() * g2z);
  }
  const double mult[10] = {1.0 / 6, 1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 60,
                           1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) intg[i] *= mult[i];
  MassProperties m;
  m.volume_m3 = intg[0];
  if (!(m.volume_m3 > 0) || !std::isfinite(m.volume_m3))
    throw ValueError("mesh encloses no volume (open, inside out or flat)");
  m.mass_kg = density * m.volume_m3;
  const Eigen::Vector3d c(intg[1] / intg[0], intg[2] / intg[0], intg[3] / intg[0]);
  m.center_of_mass = c;
  const double V = intg[0];
  Eigen::Matrix3d I;
  I(0, 0) = intg[5] + intg[6] - V * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = intg[4] + intg[6] - V * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = intg[4] + intg[5] - V * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(intg[7] - V * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(intg[8] - V * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(intg[9] - V * c.z() * c.x());
  m.inertia = density * I;
  return m;
}

}  // namespace gf
