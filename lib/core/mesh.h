// Triangle meshes as plain Eigen matrices (libigl style), in metres, object frame unless named.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace gf {

struct TriMesh {
  Eigen::MatrixX3d V;  ///< #V by 3 vertex positions
  Eigen::MatrixX3i F;  ///< #F by 3 vertex indices, counter-clockwise seen from outside

  Eigen::Index num_vertices() const { return V.rows(); }
  Eigen::Index num_faces() const { return F.rows(); }
  Eigen::Vector3d vertex(Eigen::Index i) const { return V.row(i).transpose(); }
  Eigen::AlignedBox3d Bounds() const;
  /// Sum of triangle areas (m^2).
  double Area() const;
  /// Signed volume by the divergence theorem (m^3); meaningful for closed, outward meshes.
  double SignedVolume() const;
  /// Maps every vertex by T.
  void Transform(const Eigen::Isometry3d& T);
};

/// Mass properties of a closed, outward-oriented mesh of uniform density (Mirtich / Eberly's
/// divergence-theorem integrals).
struct MassProperties {
  double volume_m3 = 0;
  double mass_kg = 0;
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< object frame (m)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the centre of mass, object axes (kg m^2)
};

/// @throws ValueError when the mesh encloses no volume (open, inside out or flat).
MassProperties ComputeMassProperties(const TriMesh& mesh, double density_kg_m3);

}  // namespace gf
