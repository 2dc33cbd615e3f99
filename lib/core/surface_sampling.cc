#include "core/surface_sampling.h"

#include <algorithm>
#include <cmath>

namespace gf {

SurfaceSampler::SurfaceSampler(const TriMesh& mesh) : mesh_(mesh), cdf_(static_cast<size_t>(mesh.num_faces())) {
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.F(f, 0)), b = mesh.vertex(mesh.F(f, 1)), c = mesh.vertex(mesh.F(f, 2));
    area_ += 0.5 * (b - a).cross(c - a).norm();
    cdf_[static_cast<size_t>(f)] = area_;
  }
}

SurfacePoint SurfaceSampler::Draw(Rng* rng, TrianglePoint how) const {
  SurfacePoint s;
  const double x = rng->Uniform() * area_;
  s.face = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::lower_bound(cdf_.begin(), cdf_.end(), x) - cdf_.begin()),
                                  mesh_.num_faces() - 1);
  const Eigen::Vector3d a = mesh_.vertex(mesh_.F(s.face, 0)), b = mesh_.vertex(mesh_.F(s.face, 1)),
                        c = mesh_.vertex(mesh_.F(s.face, 2));
  if (how == TrianglePoint::kFold) {
    double u = rng->Uniform(), v = rng->Uniform();
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    s.p = a + u * (b - a) + v * (c - a);
  } else {
    const double r = std::sqrt(rng->Uniform()), t = rng->Uniform();
    s.p = (1 - r) * a + r * (1 - t) * b + r * t * c;
  }
  const Eigen::Vector3d n = (b - a).cross(c - a);
  s.n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
  return s;
}

void SampleSurface(const TriMesh& mesh, size_t count, uint64_t seed, Eigen::MatrixX3d* points,
                   Eigen::MatrixX3d* normals) {
  const SurfaceSampler sampler(mesh);
  points->resize(static_cast<Eigen::Index>(count), 3);
  if (normals) normals->resize(static_cast<Eigen::Index>(count), 3);
  Rng rng(seed, {HashString("sample_surface")});
  for (size_t i = 0; i < count; ++i) {
    const SurfacePoint s = sampler.Draw(&rng, TrianglePoint::kFold);
    points->row(static_cast<Eigen::Index>(i)) = s.p.transpose();
    if (normals) normals->row(static_cast<Eigen::Index>(i)) = s.n.transpose();
  }
}

}  // namespace gf
