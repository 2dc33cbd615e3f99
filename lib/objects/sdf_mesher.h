// Meshing of implicit surfaces (internal to lib/objects): CGAL Mesh_3 behind a plain
// interface, so that CGAL stays in sdf_mesher.cc.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>

#include "core/mesh.h"

namespace gf::internal {

/// A signed distance-like function: negative inside, positive outside (metres).
using Sdf = std::function<double(const Eigen::Vector3d& p)>;

struct ImplicitMeshParams {
  Eigen::Vector3d inside_point = Eigen::Vector3d::Zero();  ///< sdf(inside_point) < 0
  double bound_radius_m = 0.2;  ///< a sphere about inside_point that contains the whole surface
  double facet_size_m = 0.004;  ///< surface Delaunay ball radius bound (about the triangle size)
  double distance_m = 0.0003;   ///< facet-to-surface distance bound
  double angle_deg = 25;        ///< minimum triangle angle
  uint64_t seed = 1;            ///< the mesher's initial points (results are deterministic per seed)
};

/// A closed, manifold, outward-oriented triangle mesh of the zero set of `sdf` (the component
/// reached from `inside_point`). @throws std::runtime_error when the mesher produces no or a broken
/// surface.
TriMesh MeshImplicit(const Sdf& sdf, const ImplicitMeshParams& params);

}  // namespace gf::internal
