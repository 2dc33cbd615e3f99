#include "core/transform.h"

#include <Eigen/SVD>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace gf {

bool IsRigid(const Eigen::Matrix4d& T, double tol, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (!T.allFinite()) return fail("transform has non-finite entries");
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol)
    return fail("bottom row is not [0 0 0 1]");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol) {
    std::ostringstream s;
    s << "rotation is not orthonormal (|R^T R - I| = " << ortho << ")";
    return fail(s.str());
  }
  if (R.determinant() < 0) return fail("rotation is a reflection (det < 0)");
  return true;
}

Eigen::Isometry3d TransformFromJson(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 4) throw ValueError("transform is not a 4x4 array");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    if (!j[r].is_array() || j[r].size() != 4)
      throw ValueError("transform is not a 4x4 array");
    for (int c = 0; c < 4; ++c) {
      if (!j[r][c].is_number()) throw ValueError("transform has a non-number entry");
      M(r, c) = j[r][c].get<double>();
    }
  }
  std::string why;
  if (!IsRigid(M, 1e-6, &why)) throw ValueError("not a rigid transform: " + why);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = M;
  return T;
}

nlohmann::json TransformToJson(const Eigen::Isometry3d& T) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(T.matrix()(r, c));
    j.push_back(row);
  }
  return j;
}

Eigen::Isometry3d RotZ(double angle_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

Eigen::Isometry3d NearestRigid(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixU() * D * svd.matrixV().transpose();
  T.translation() = t;
  return T;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);  // image +x = right when +y is down
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

double RotationAngle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = std::clamp(((R_a.transpose() * R_b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

}  // namespace gf
