// Oriented point clouds (fuse's cloud.ply) as plain Eigen matrices, for every stage that reads them
// (mesh, runtime). The file is a binary PLY, object frame, metres, with per-point normals pointing
// out of the object.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace gf {

struct OrientedCloud {
  Eigen::MatrixX3d points;   ///< #P by 3 positions (m)
  Eigen::MatrixX3d normals;  ///< #P by 3 unit outward normals

  Eigen::Index size() const { return points.rows(); }
};

/// Reads a PLY point cloud with normals (properties x y z nx ny nz, or PCL's normal_x...).
/// @throws InputError naming the file when it is missing, unreadable, holds no points, lacks normals,
/// or has non-finite values.
OrientedCloud ReadCloud(const std::filesystem::path& file);

/// A PLY mesh's vertex positions and polygons as PCL's PLY reader reads them, for LoadMesh's binary PLYs
/// that Debian's assimp misreads (mesh_io.cc). @throws InputError naming the file when unreadable or
/// without x, y, z.
void ReadPlyPolygonsWithPcl(const std::filesystem::path& file, Eigen::MatrixX3d* vertices,
                            std::vector<std::vector<int>>* polygons);

/// Writes a binary PLY (x y z nx ny nz as float), atomically. @throws Error on I/O failure.
void WriteCloud(const std::filesystem::path& file, const OrientedCloud& cloud);

}  // namespace gf
