// Eigen <-> Bullet conversions for the simulator's sources (internal: sim.h stays Bullet-free).
// Bullet is built in single precision: every conversion to Bullet rounds to float.
#pragma once

#include <LinearMath/btTransform.h>

#include <Eigen/Geometry>

namespace gf::sim_internal {

inline btVector3 ToBt(const Eigen::Vector3d& v) {
  return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z()));
}
inline Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

inline btTransform ToBt(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.rotation();
  btMatrix3x3 basis(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)), btScalar(R(1, 0)),
                    btScalar(R(1, 1)), btScalar(R(1, 2)), btScalar(R(2, 0)), btScalar(R(2, 1)),
                    btScalar(R(2, 2)));
  return btTransform(basis, ToBt(Eigen::Vector3d(T.translation())));
}

inline Eigen::Isometry3d ToEigen(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = b[r][c];
  out.translation() = ToEigen(T.getOrigin());
  return out;
}

/// The pure translation by t.
inline Eigen::Isometry3d Translate(const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = t;
  return T;
}

}  // namespace gf::sim_internal
