// Area-weighted sampling of a triangle mesh's surface, the one implementation for every stage (grasp
// candidates, labels' SRNet targets, registration models, reconstruction accuracy).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/mesh.h"
#include "core/random.h"

namespace gf {

/// How a uniform point of a triangle (a, b, c) is drawn from two uniforms u, v in [0, 1). Both are
/// uniform over the triangle; they place different points for the same draws, and outputs of record
/// (grasps.json, srnet_target.npy) depend on which, so each caller keeps the one it has always used.
enum class TrianglePoint {
  kFold,  ///< a + u (b - a) + v (c - a), with (u, v) -> (1 - u, 1 - v) when u + v > 1
  kSqrt,  ///< (1 - s) a + s (1 - v) b + s v c, s = sqrt(u)
};

struct SurfacePoint {
  Eigen::Vector3d p;  ///< on the surface
  Eigen::Vector3d n;  ///< the face's unit normal (by its winding); +z for a degenerate face
  Eigen::Index face = 0;
};

/// A face table by cumulative area, built once per mesh; each Draw takes three uniforms from `rng`
/// (the face, then the two of TrianglePoint), so callers choose how generators map to samples.
class SurfaceSampler {
 public:
  explicit SurfaceSampler(const TriMesh& mesh);
  /// Total area (m^2); 0 when the mesh has none (then Draw must not be called).
  double area() const { return area_; }
  SurfacePoint Draw(Rng* rng, TrianglePoint how) const;

 private:
  const TriMesh& mesh_;
  std::vector<double> cdf_;
  double area_ = 0;
};

/// `count` points from one generator Rng(seed, {HashString("sample_surface")}), kFold, with the
/// faces' unit normals (#count by 3 each; `normals` may be null).
void SampleSurface(const TriMesh& mesh, size_t count, uint64_t seed, Eigen::MatrixX3d* points,
                   Eigen::MatrixX3d* normals);

}  // namespace gf
