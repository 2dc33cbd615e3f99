// Judging a registration: how much of the object a view shows, which rotations map the object onto
// itself (a depth-only registration cannot tell them apart), and the pose error up to those symmetries.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "core/mesh.h"
#include "runtime/weights.h"

namespace gf {

/// Points uniform on the mesh surface (area weighted) with their face normals, from Rng(seed).
struct SurfaceSample {
  Eigen::MatrixX3d points, normals;
};
SurfaceSample SampleMeshSurfaceWithNormals(const TriMesh& mesh, int n, uint64_t seed);

/// Fraction of the object's surface the image shows: samples (object frame) placed by `T_cam_obj`
/// that face the camera within `max_angle_deg` (a depth sensor gets nothing from grazing surfaces),
/// project into the mask and agree with the measured depth within `tolerance_m` (plus what a pixel's
/// footprint allows at that angle).
double VisibleFraction(const SurfaceSample& surface_obj, const Eigen::Isometry3d& T_cam_obj, const RgbdImage& image,
                       double tolerance_m = 0.005, double max_angle_deg = 80);

/// The proper rotations about the principal axes through the centroid (quarter and half turns) that
/// map `points_obj` onto itself: their mean nearest distance exceeds the sampling's own by at most
/// `tolerance_m`. Always holds the identity.
/// Each is T_obj_obj' (a pose T_cam_obj is indistinguishable from T_cam_obj * S).
std::vector<Eigen::Isometry3d> ModelSymmetries(const Eigen::MatrixX3d& points_obj, double tolerance_m = 0.0005);

struct PoseError {
  double t_m = 0, r_deg = 0;
};

/// The error of `T_cam_obj_est` against the nearest of `T_cam_obj_true * S` over `symmetries`
/// (nearest by t / 3 mm + r / 2 deg).
PoseError SymmetricPoseError(const Eigen::Isometry3d& T_cam_obj_est, const Eigen::Isometry3d& T_cam_obj_true,
                             const std::vector<Eigen::Isometry3d>& symmetries);

}  // namespace gf
