#include "io/cloud_io.h"
#include "io/ply_header.h"

#include <array>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/pclio_plugin_abi.h"

namespace fs = std::filesystem;

namespace gf {

namespace {
// PCL's PLY reader and writer, from libgf_pclio.so (pclio_plugin_abi.h).
using Points6 = std::vector<std::array<float, 6>>;
#define GF_PCL(fn) GF_PLUGIN_FN("libgf_pclio.so", fn, "reading and writing PLY clouds (PCL)")
}  // namespace

OrientedCloud ReadCloud(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "missing point cloud");
  // A cloud is always a PLY, so anything else is refused before PCL reads it: on an empty file PCL's
  // parser branches on an uninitialised value (valgrind, in the test fuzz_seeds_valgrind.cloud).
  CheckPlyHeader(file);  // first: it names a misplaced or miscased magic
  if (!HasPlyMagic(file))
    throw InputError(file, fs::file_size(file, ec) == 0 ? "empty point cloud file"
                                                        : "not a PLY point cloud (its first line is not 'ply')");
  static const auto read = GF_PCL(gf_pclio_read_cloud);
  Points6 cloud;
  std::string why;
  if (read(file.c_str(), &cloud, &why) != 0) throw InputError(file, why);
  if (cloud.empty()) throw InputError(file, "point cloud holds no points");
  OrientedCloud out;
  out.points.resize(static_cast<Eigen::Index>(cloud.size()), 3);
  out.normals.resize(static_cast<Eigen::Index>(cloud.size()), 3);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    const Eigen::Vector3d x(p[0], p[1], p[2]), n(p[3], p[4], p[5]);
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
  static const auto read = GF_PCL(gf_pclio_read_polygons);
  std::vector<std::array<float, 3>> points;
  std::string why;
  if (read(file.c_str(), &points, polygons, &why) != 0) throw InputError(file, why);
  vertices->resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i)
    vertices->row(static_cast<Eigen::Index>(i)) << points[i][0], points[i][1], points[i][2];
}

void WriteCloud(const fs::path& file, const OrientedCloud& cloud) {
  static const auto write = GF_PCL(gf_pclio_write_cloud);
  Points6 points(static_cast<size_t>(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f x = cloud.points.row(i).transpose().cast<float>();
    const Eigen::Vector3f n = cloud.normals.row(i).transpose().cast<float>();
    points[static_cast<size_t>(i)] = {x.x(), x.y(), x.z(), n.x(), n.y(), n.z()};
  }
  WriteAtomic(file, [&](const fs::path& tmp) {
    std::string why;
    if (write(tmp.c_str(), &points, &why) != 0) throw Error(file.string() + ": " + why);
  });
}

}  // namespace gf
