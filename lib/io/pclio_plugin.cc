// libgf_pclio.so: PCL's PLY reader and writer for point clouds (io/cloud_io.h), loaded by gf_io only
// when a cloud is read or written (io/plugin.h): libpcl_io brings VTK and 54 more libraries, which
// cost every graspforge process 0.044 s to start, and six of a dataset's eight stage commands never
// touch a cloud. The functions return 0, or 1 with the reason in `why` for a file that is not such a
// cloud (the caller's InputError).
#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <array>
#include <string>
#include <vector>

#include "io/pclio_plugin_abi.h"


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

// Every vertex's x, y, z, nx, ny, nz.
GF_PLUGIN_EXPORT int gf_pclio_read_cloud(const char* file, std::vector<std::array<float, 6>>* points, std::string* why) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // the library never prints
  pcl::PCLPointCloud2 blob;
  pcl::PLYReader reader;
  if (reader.read(file, blob) < 0) return *why = "unreadable PLY point cloud", 1;
  RenameFields(&blob, kPlyNames, kPclNames);
  auto has = [&](const std::string& name) {
    for (const auto& f : blob.fields)
      if (f.name == name) return true;
    return false;
  };
  if (!has("x") || !has("y") || !has("z")) return *why = "PLY has no x, y, z vertex properties", 1;
  if (!has("normal_x") || !has("normal_y") || !has("normal_z"))
    return *why = "point cloud has no normals (nx, ny, nz)", 1;
  // fromPCLPointCloud2 takes &cloud[0] of the empty cloud (UBSan; fuzz seed cloud/no_points.ply).
  if (size_t(blob.width) * blob.height == 0) return *why = "point cloud holds no points", 1;
  pcl::PointCloud<pcl::PointNormal> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  points->clear();
  points->reserve(cloud.size());
  for (const auto& p : cloud) points->push_back({p.x, p.y, p.z, p.normal_x, p.normal_y, p.normal_z});
  return 0;
}

// A PLY mesh's vertices and polygons, as PCL reads them.
GF_PLUGIN_EXPORT int gf_pclio_read_polygons(const char* file, std::vector<std::array<float, 3>>* vertices,
                                            std::vector<std::vector<int>>* polygons, std::string* why) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  pcl::PolygonMesh mesh;
  pcl::PLYReader reader;
  if (reader.read(file, mesh) < 0) return *why = "unreadable PLY mesh", 1;
  bool has_x = false;
  for (const auto& f : mesh.cloud.fields) has_x = has_x || f.name == "x";
  if (!has_x) return *why = "PLY has no x, y, z vertex properties", 1;
  vertices->clear();
  if (size_t(mesh.cloud.width) * mesh.cloud.height > 0) {  // fromPCLPointCloud2 indexes an empty cloud
    pcl::PointCloud<pcl::PointXYZ> points;
    pcl::fromPCLPointCloud2(mesh.cloud, points);
    vertices->reserve(points.size());
    for (const auto& p : points) vertices->push_back({p.x, p.y, p.z});
  }
  polygons->clear();
  polygons->reserve(mesh.polygons.size());
  for (const auto& poly : mesh.polygons) polygons->emplace_back(poly.vertices.begin(), poly.vertices.end());
  return 0;
}

// A binary PLY of the points (x, y, z, nx, ny, nz, curvature 0) at `file`.
GF_PLUGIN_EXPORT int gf_pclio_write_cloud(const char* file, const std::vector<std::array<float, 6>>* points,
                                          std::string* why) {
  pcl::PointCloud<pcl::PointNormal> pc;
  pc.resize(points->size());
  for (size_t i = 0; i < points->size(); ++i) {
    const auto& q = (*points)[i];
    auto& p = pc[i];
    p.x = q[0], p.y = q[1], p.z = q[2];
    p.normal_x = q[3], p.normal_y = q[4], p.normal_z = q[5];
    p.curvature = 0;
  }
  pc.width = static_cast<uint32_t>(pc.size());
  pc.height = 1;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(pc, blob);
  RenameFields(&blob, kPclNames, kPlyNames);
  pcl::PLYWriter writer;
  if (writer.writeBinary(file, blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), false) < 0)
    return *why = "cannot write PLY", 1;
  return 0;
}
