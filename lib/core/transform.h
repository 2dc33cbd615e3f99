// Rigid transforms. `T_a_b` maps coordinates in frame b into frame a: p_a = T_a_b * p_b (DESIGN.md).
// In JSON a transform is a row-major nested 4x4 array [[r00,r01,r02,tx],...,[0,0,0,1]].
#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace gf {

/// True when `T` is a finite rigid transform: orthonormal rotation with det +1 (within `tol`) and
/// bottom row [0 0 0 1]. On failure `why` (if given) says what is wrong.
bool IsRigid(const Eigen::Matrix4d& T, double tol = 1e-6, std::string* why = nullptr);

/// Parses a 4x4 row-major JSON array. @throws ValueError when not 4x4 numbers or not rigid
/// (within 1e-6); callers wrap it into an InputError naming their file.
Eigen::Isometry3d TransformFromJson(const nlohmann::json& j);

/// The 4x4 row-major nested array of `T`.
nlohmann::json TransformToJson(const Eigen::Isometry3d& T);

/// Rotation by `angle_rad` about +z (the turntable axis).
Eigen::Isometry3d RotZ(double angle_rad);

/// The nearest rigid transform to an arbitrary 3x3 + translation (SVD projection onto SO(3), det +1).
Eigen::Isometry3d NearestRigid(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

/// A camera/tool frame at `eye` looking at `target` in OpenCV convention (+z forward, +y down), with
/// `up` the world direction that should appear up in the image. Returns T_world_cam.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up);

/// Rotation angle (radians) of R_a^T R_b: the geodesic distance between two rotations.
double RotationAngle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

}  // namespace gf
