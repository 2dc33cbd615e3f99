// How an object mesh becomes convex collision parts (internal to lib/sim; Bullet-free): one convex
// hull, the voxel solid merged into boxes (keeps a mug's cavity and handle), or Bullet's HACD on a
// decimated copy. MakeSimObject (sim.h) picks among them; world.cc turns the parts into Bullet shapes.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/mesh.h"
#include "sim/sim.h"

namespace gf::sim_internal {

/// Convex hull of a point set as a closed triangle mesh (outward), via Bullet's hull computer; empty
/// for fewer than 4 points.
TriMesh ConvexHullMesh(const Eigen::MatrixX3d& points);

/// Keeps at most `max_points` of `points` by farthest-point sampling (deterministic: starts at the
/// point farthest from the centroid), so a hull keeps its extreme corners.
Eigen::MatrixX3d FarthestPoints(const Eigen::MatrixX3d& points, int max_points);

/// Approximate convex decomposition with Bullet's HACD on a decimated copy of the mesh: at most
/// options.hacd_max_parts parts (the largest), each of at most options.hull_max_vertices points.
std::vector<Eigen::MatrixX3d> HacdParts(const TriMesh& mesh, const SimObjectOptions& options);

/// The solid as axis-aligned boxes: voxelised by ray parity along z (so cavities, walls and handles
/// survive as they are, unlike a hull), then greedily merged into as few boxes as possible. Each
/// part is the 8 corners of one box. @throws ValueError when the grid would be too fine.
std::vector<Eigen::MatrixX3d> VoxelParts(const TriMesh& mesh, const SimObjectOptions& options);

}  // namespace gf::sim_internal
