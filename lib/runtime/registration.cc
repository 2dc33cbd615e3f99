#include "runtime/registration.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/random.h"
#include "core/rng_streams.h"
#include "core/surface_sampling.h"
#include "core/transform.h"
#include "runtime/align.h"

namespace gf {

SurfaceSample SampleMeshSurfaceWithNormals(const TriMesh& mesh, int n, uint64_t seed) {
  const SurfaceSampler sampler(mesh);
  if (!(sampler.area() > 0)) throw WorkError("the mesh has no area to sample");
  SurfaceSample s;
  s.points.resize(n, 3);
  s.normals.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    Rng rng(seed, {stream::kMeshSurfaceSample, uint64_t(i)});
    const SurfacePoint p = sampler.Draw(&rng, TrianglePoint::kSqrt);
    s.points.row(i) = p.p.transpose();
    s.normals.row(i) = p.n.transpose();
  }
  return s;
}

double VisibleFraction(const SurfaceSample& s, const Eigen::Isometry3d& T_cam_obj, const RgbdImage& im, double tol,
                       double max_angle_deg) {
  const double min_cos = std::cos(max_angle_deg * M_PI / 180);
  if (s.points.rows() == 0) return 0;
  Eigen::Index seen = 0;
  for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
    const Eigen::Vector3d p = T_cam_obj * Eigen::Vector3d(s.points.row(i).transpose());
    const Eigen::Vector3d n = T_cam_obj.linear() * Eigen::Vector3d(s.normals.row(i).transpose());
    const double cos_theta = -n.dot(p.normalized());
    if (p.z() <= 0 || cos_theta < min_cos || cos_theta <= 0) continue;
    const auto px = im.camera.Pixel(p);
    if (!px) continue;
    const int u = px->x(), v = px->y();
    const uint16_t d = im.depth.at<uint16_t>(v, u);
    if (d == 0 || im.mask.at<uint8_t>(v, u) < 128) continue;
    // The nearest pixel centre sees the surface up to a pixel's footprint away: on a face turned
    // away by theta the depth there differs by up to footprint * tan(theta).
    const double footprint = p.z() / im.camera.fx;
    seen += std::abs(d * im.depth_scale - p.z()) <= tol + footprint * std::sqrt(1 - cos_theta * cos_theta) / cos_theta;
  }
  return double(seen) / double(s.points.rows());
}

std::vector<Eigen::Isometry3d> ModelSymmetries(const Eigen::MatrixX3d& p, double tol) {
  std::vector<Eigen::Isometry3d> out{Eigen::Isometry3d::Identity()};
  if (p.rows() < 20) return out;
  Eigen::Vector3d c;
  const Eigen::Matrix3d axes = PrincipalAxes(p, &c);
  // The even points are indexed, the odd ones queried: the identity's mean distance is then the
  // sampling's own spacing, and a symmetry may exceed it by at most `tol`.
  Eigen::MatrixX3d even((p.rows() + 1) / 2, 3);
  for (Eigen::Index i = 0; i < even.rows(); ++i) even.row(i) = p.row(2 * i);
  const PointIndex index(even);
  auto mean_distance = [&](const Eigen::Isometry3d& S) {
    double sum = 0;
    Eigen::Index n = 0;
    for (Eigen::Index i = 1; i < p.rows(); i += 2, ++n) {
      double d2 = 0;
      index.Nearest(S * Eigen::Vector3d(p.row(i).transpose()), &d2);
      sum += std::sqrt(d2);
    }
    return sum / double(n);
  };
  const double base = mean_distance(Eigen::Isometry3d::Identity());
  for (int axis = 0; axis < 3; ++axis)
    for (int quarter = 1; quarter <= 3; ++quarter) {
      // Principal axes are only approximate (two nearly equal extents mix their axes): each guess is
      // refined by ICP of the model onto itself before it is judged.
      const Eigen::Isometry3d guess = Eigen::Translation3d(c) *
                                      Eigen::AngleAxisd(quarter * M_PI / 2, axes.col(axis)) *
                                      Eigen::Translation3d(-c);
      const Eigen::Isometry3d S = RefineByIcp(p, even, guess, 30, 0.01);
      if (mean_distance(S) > base + tol) continue;
      bool known = false;
      for (const auto& K : out)
        known |= RotationAngle(K.linear(), S.linear()) < 0.05 && (K.translation() - S.translation()).norm() < 0.002;
      if (!known) out.push_back(S);
    }
  return out;
}

PoseError SymmetricPoseError(const Eigen::Isometry3d& T_est, const Eigen::Isometry3d& T_true,
                             const std::vector<Eigen::Isometry3d>& symmetries) {
  PoseError best{1e9, 1e9};
  double best_cost = 1e18;
  for (const auto& S : symmetries) {
    const Eigen::Isometry3d T = T_true * S;
    PoseError e{(T_est.translation() - T.translation()).norm(), RotationAngle(T_est.linear(), T.linear()) * 180 / M_PI};
    const double cost = e.t_m / 0.003 + e.r_deg / 2;
    if (cost < best_cost) best_cost = cost, best = e;
  }
  return best;
}

}  // namespace gf
