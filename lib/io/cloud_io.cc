#include "io/cloud_io.h"
#include "io/ply_header.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/console/print.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

namespace {
// PCL names normals normal_x..., most other tools (Open3D, MeshLab, CloudCompare) nx...: files carry
// the common names, PCL types the PCL ones.
void RenameFields(pcl::PCLPointCloud2* c, const char* const from[3], const char* const to[3]) {
  for (auto& f : c->fields)
    for (int k = 0; k < 3; ++k)
      if (f.name == from[k]) f.name = to[k];
}
const char* const kPclNames[3] = {"normal_x", "normal_y", "normal_z"};
const char* const kPlyNames[3] = {"nx", "ny", "nz"};
}  // namespace

OrientedCloud ReadCloud(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "missing point cloud");
  // A cloud is always a PLY, so anything else is refused before PCL reads it: on an empty file PCL's
  // parser branches on an uninitialised value (valgrind, in the test fuzz_seeds_valgrind.cloud).
  if (!HasPlyMagic(file))
    throw InputError(file, fs::file_size(file, ec) == 0 ? "empty point cloud file"
                                                        : "not a PLY point cloud (its first line is not 'ply')");
  CheckPlyHeader(file);
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // the library never prints
  pcl::PCLPointCloud2 blob;
  pcl::PLYReader reader;
  if (reader.read(file.string(), blob) < 0) throw InputError(file, "unreadable PLY point cloud");
  RenameFields(&blob, kPlyNames, kPclNames);
  auto has = [&](const std::string& name) {
    for (const auto& f : blob.fields)
      if (f.name == name) return true;
    return false;
  };
  if (!has("x") || !has("y") || !has("z")) throw InputError(file, "PLY has no x, y, z vertex properties");
  if (!has("normal_x") || !has("normal_y") || !has("normal_z"))
    throw InputError(file, "point cloud has no normals (nx, ny, nz)");
  pcl::PointCloud<pcl::PointNormal> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  if (cloud.empty()) throw InputError(file, "point cloud holds no points");
  OrientedCloud out;
  out.points.resize(static_cast<Eigen::Index>(cloud.size()), 3);
  out.normals.resize(static_cast<Eigen::Index>(cloud.size()), 3);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    const Eigen::Vector3d x(p.x, p.y, p.z), n(p.normal_x, p.normal_y, p.normal_z);
    if (!x.allFinite() || !n.allFinite())
      throw InputError(file, "point " + std::to_string(i) + " has a non-finite position or normal");
    const double len = n.norm();
    if (!(len > 1e-6)) throw InputError(file, "point " + std::to_string(i) + " has a zero normal");
    out.points.row(static_cast<Eigen::Index>(i)) = x.transpose();
    out.normals.row(static_cast<Eigen::Index>(i)) = (n / len).transpose();
  }
  return out;
}

void ReadPlyPolygonsWithPcl(const fs::path& file, Eigen::MatrixX3d* vertices, std::vector<std::vector<int>>* polygons) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  pcl::PolygonMesh mesh;
  pcl::PLYReader reader;
  if (reader.read(file.string(), mesh) < 0) throw InputError(file, "unreadable PLY mesh");
  bool has_x = false;
  for (const auto& f : mesh.cloud.fields) has_x = has_x || f.name == "x";
  if (!has_x) throw InputError(file, "PLY has no x, y, z vertex properties");
  pcl::PointCloud<pcl::PointXYZ> points;
  pcl::fromPCLPointCloud2(mesh.cloud, points);
  vertices->resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i)
    vertices->row(static_cast<Eigen::Index>(i)) << points[i].x, points[i].y, points[i].z;
  polygons->clear();
  polygons->reserve(mesh.polygons.size());
  for (const auto& poly : mesh.polygons) polygons->emplace_back(poly.vertices.begin(), poly.vertices.end());
}

void WriteCloud(const fs::path& file, const OrientedCloud& cloud) {
  pcl::PointCloud<pcl::PointNormal> pc;
  pc.resize(static_cast<size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    auto& p = pc[static_cast<size_t>(i)];
    p.getVector3fMap() = cloud.points.row(i).transpose().cast<float>();
    p.getNormalVector3fMap() = cloud.normals.row(i).transpose().cast<float>();
    p.curvature = 0;
  }
  pc.width = static_cast<uint32_t>(pc.size());
  pc.height = 1;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(pc, blob);
  RenameFields(&blob, kPclNames, kPlyNames);
  WriteAtomic(file, [&](const fs::path& tmp) {
    pcl::PLYWriter writer;
    if (writer.writeBinary(tmp.string(), blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), false) < 0) throw Error(file.string() + ": cannot write PLY");
  });
}

}  // namespace gf
