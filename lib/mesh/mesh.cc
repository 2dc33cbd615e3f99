#include "mesh/mesh.h"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/marching_cubes.h>  // edgeTable / triTable only

#include <algorithm>
#include <chrono>
#include <functional>
#include <numeric>
#include <unordered_map>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mesh_topology.h"
#include "core/parallel.h"
#include "core/random.h"

namespace gf {

void MeshOptions::Serialize(OptionsVisitor* v) {
  v->Visit("voxel_m", &voxel_m, "signed distance grid voxel edge (m)", Above(0));
  v->Visit("splat_radius_voxels", &splat_radius_voxels, "each point informs voxels this near (voxels)", AtLeast(1));
  v->Visit("flat_base", &flat_base, "close the unseen underside with a flat base at z = base_z_m");
  v->Visit("base_z_m", &base_z_m, "height of the flat base (m; the turntable is z = 0)", Finite());
  v->Visit("faces", &faces, "decimate to about this many faces (0 = keep)", AtLeast(0));
  v->Visit("mass_kg", &mass_kg, "object mass (kg): a positive mass sets the density from the volume; 0 = use density",
           AtLeast(0));
  v->Visit("density_kg_m3", &density_kg_m3, "density used when mass_kg is 0 (kg/m^3)", Above(0));
  v->Visit("min_points", &min_points, "fewer cloud points than this is an input error", AtLeast(4));
  v->Visit("check_self_intersections", &check_self_intersections,
           "check the final mesh for self-intersections (exact, CGAL)");
  v->Visit("wrap_alpha_voxels", &wrap_alpha_voxels, "alpha wrapping fallback: alpha (voxels)", Above(0));
  v->Visit("wrap_offset_voxels", &wrap_offset_voxels, "alpha wrapping fallback: offset (voxels)", Above(0));
}

std::string MeshOptions::Check() const {
  if (auto why = CheckOptionRanges(*this); !why.empty()) return why;
  if (faces > 0 && faces < 20) return "faces must be 0 or >= 20";
  return "";
}

namespace {

struct Grid {
  Eigen::Vector3d lo;  ///< centre of voxel (0, 0, 0)
  double voxel = 0;
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> value;
  size_t at(int i, int j, int k) const {
    return (static_cast<size_t>(k) * ny + static_cast<size_t>(j)) * nx + static_cast<size_t>(i);
  }
  Eigen::Vector3d centre(int i, int j, int k) const { return lo + voxel * Eigen::Vector3d(i, j, k); }
};

// The grid over the cloud's bounds plus the splat radius and a margin (down to the base with
// flat_base), values unset.
Grid MakeGrid(const OrientedCloud& cloud, const MeshOptions& o) {
  Grid g;
  g.voxel = o.voxel_m;
  const double R = o.splat_radius_voxels * o.voxel_m;
  Eigen::Vector3d mn = cloud.points.colwise().minCoeff().transpose();
  Eigen::Vector3d mx = cloud.points.colwise().maxCoeff().transpose();
  const double margin = R + 2 * o.voxel_m;
  mn.array() -= margin;
  mx.array() += margin;
  if (o.flat_base) {
    mn.z() = std::min(mn.z(), o.base_z_m - 2 * o.voxel_m);
    if (mx.z() <= o.base_z_m) throw WorkError("mesh: the cloud lies entirely below the base (base_z_m)");
    mn.z() = std::max(mn.z(), o.base_z_m - 2 * o.voxel_m);
  }
  g.lo = mn;
  g.nx = static_cast<int>(std::ceil((mx.x() - mn.x()) / g.voxel)) + 1;
  g.ny = static_cast<int>(std::ceil((mx.y() - mn.y()) / g.voxel)) + 1;
  g.nz = static_cast<int>(std::ceil((mx.z() - mn.z()) / g.voxel)) + 1;
  const double total = static_cast<double>(g.nx) * g.ny * g.nz;
  if (total > 3e8)
    throw WorkError("mesh: the cloud spans " + std::to_string(g.nx) + "x" + std::to_string(g.ny) + "x" +
                    std::to_string(g.nz) + " voxels; increase voxel_m");
  return g;
}

// Splats every point's tangent plane into the voxels within R of it: the Gaussian-weighted sum of
// signed plane distances (`acc`) and of weights (`wsum`) per voxel. Done per z slab, each slab
// looping over the points in index order, so sums are identical for any thread count.
void SplatTangentPlanes(const OrientedCloud& cloud, const Grid& g, double R, double reach_voxels, int threads,
                        std::vector<float>* acc, std::vector<float>* wsum) {
  const int reach = static_cast<int>(std::ceil(reach_voxels));
  const double inv2s2 = 1.0 / (2.0 * g.voxel * g.voxel);
  const Eigen::Index np = cloud.size();
  std::vector<std::vector<Eigen::Index>> by_slice(static_cast<size_t>(g.nz));
  for (Eigen::Index p = 0; p < np; ++p) {
    const int kc = static_cast<int>(std::lround((cloud.points(p, 2) - g.lo.z()) / g.voxel));
    for (int k = std::max(0, kc - reach); k <= std::min(g.nz - 1, kc + reach); ++k)
      by_slice[static_cast<size_t>(k)].push_back(p);
  }
  ParallelFor(static_cast<size_t>(g.nz), threads, [&](size_t kk) {
    const int k = static_cast<int>(kk);
    for (const Eigen::Index p : by_slice[kk]) {
      const Eigen::Vector3d x = cloud.points.row(p).transpose(), nrm = cloud.normals.row(p).transpose();
      const int ic = static_cast<int>(std::lround((x.x() - g.lo.x()) / g.voxel));
      const int jc = static_cast<int>(std::lround((x.y() - g.lo.y()) / g.voxel));
      for (int j = std::max(0, jc - reach); j <= std::min(g.ny - 1, jc + reach); ++j)
        for (int i = std::max(0, ic - reach); i <= std::min(g.nx - 1, ic + reach); ++i) {
          const Eigen::Vector3d d = g.centre(i, j, k) - x;
          const double d2 = d.squaredNorm();
          if (d2 > R * R) continue;
          const double w = std::exp(-d2 * inv2s2);
          const size_t a = g.at(i, j, k);
          (*acc)[a] += static_cast<float>(w * nrm.dot(d));
          (*wsum)[a] += static_cast<float>(w);
        }
    }
  });
}

// Each voxel's value: the splatted average where points informed it; farther from the cloud only the
// sign matters, that of the nearest point's tangent plane, which is what closes the model where
// nothing was seen. The base and the grid's outer layer are outside, so the surface always closes.
void ResolveValues(const OrientedCloud& cloud, const std::vector<float>& acc, const std::vector<float>& wsum,
                   double R, const MeshOptions& o, int threads, Grid* grid) {
  Grid& g = *grid;
  const Eigen::Index np = cloud.size();
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(static_cast<size_t>(np));
  for (Eigen::Index p = 0; p < np; ++p)
    (*pc)[static_cast<size_t>(p)] = pcl::PointXYZ(static_cast<float>(cloud.points(p, 0)),
                                                 static_cast<float>(cloud.points(p, 1)),
                                                 static_cast<float>(cloud.points(p, 2)));
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(pc);
  g.value.assign(acc.size(), 0.f);
  constexpr float kMinWeight = 1e-3f;
  ParallelFor(static_cast<size_t>(g.nz), threads, [&](size_t kk) {
    const int k = static_cast<int>(kk);
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const size_t a = g.at(i, j, k);
        const Eigen::Vector3d c = g.centre(i, j, k);
        float v;
        if (wsum[a] > kMinWeight) {
          v = acc[a] / wsum[a];
        } else {
          pcl::PointXYZ q(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
          tree.nearestKSearch(q, 1, idx, d2);
          const Eigen::Index p = idx[0];
          const double s = cloud.normals.row(p).dot((c - cloud.points.row(p).transpose()).transpose());
          v = static_cast<float>((s >= 0 ? 1.0 : -1.0) * std::max(R, std::sqrt(static_cast<double>(d2[0]))));
        }
        if (o.flat_base) v = std::max(v, static_cast<float>(o.base_z_m - c.z()));
        if (i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1)
          v = std::max(v, static_cast<float>(g.voxel));
        if (v == 0.f) v = 1e-9f;  // no vertex exactly on a grid corner: no degenerate triangles
        g.value[a] = v;
      }
  });
}

Grid SignedDistance(const OrientedCloud& cloud, const MeshOptions& o, int threads, const ProgressFn& progress) {
  Grid g = MakeGrid(cloud, o);
  const double R = o.splat_radius_voxels * o.voxel_m;
  const size_t n = static_cast<size_t>(g.nx) * g.ny * g.nz;
  std::vector<float> acc(n, 0.f), wsum(n, 0.f);
  SplatTangentPlanes(cloud, g, R, o.splat_radius_voxels, threads, &acc, &wsum);
  Report(progress, 1, 3, "sdf");
  ResolveValues(cloud, acc, wsum, R, o, threads, &g);
  Report(progress, 2, 3, "sdf");
  return g;
}

// Marching cubes with PCL's case tables (Bourke's), corner order as PCL uses them; each vertex is
// created once per grid edge, so the mesh is connected and closed by construction.
TriMesh MarchingCubes(const Grid& g) {
  static const int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1},
                                    {0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}};
  static const int kEdge[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                   {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  const size_t n = g.value.size();
  std::vector<int> vid(3 * n, -1);  // vertex of the edge leaving grid point a along axis
  std::vector<Eigen::Vector3d> verts;
  std::vector<Eigen::Vector3i> faces;
  auto edge_vertex = [&](int i, int j, int k, int axis) {
    const size_t a = g.at(i, j, k);
    int& id = vid[3 * a + static_cast<size_t>(axis)];
    if (id >= 0) return id;
    const int i1 = i + (axis == 0), j1 = j + (axis == 1), k1 = k + (axis == 2);
    const double v0 = g.value[a], v1 = g.value[g.at(i1, j1, k1)];
    const double t = v0 / (v0 - v1);
    Eigen::Vector3d p = g.centre(i, j, k);
    p[axis] += t * g.voxel;
    id = static_cast<int>(verts.size());
    verts.push_back(p);
    return id;
  };
  for (int k = 0; k + 1 < g.nz; ++k)
    for (int j = 0; j + 1 < g.ny; ++j)
      for (int i = 0; i + 1 < g.nx; ++i) {
        int cube = 0;
        float val[8];
        for (int c = 0; c < 8; ++c) {
          val[c] = g.value[g.at(i + kCorner[c][0], j + kCorner[c][1], k + kCorner[c][2])];
          if (val[c] < 0.f) cube |= 1 << c;
        }
        if (pcl::edgeTable[cube] == 0) continue;
        int ev[12];
        for (int e = 0; e < 12; ++e) {
          if (!(pcl::edgeTable[cube] & (1 << e))) continue;
          const int* a = kCorner[kEdge[e][0]];
          const int* b = kCorner[kEdge[e][1]];
          int axis = 0;
          while (a[axis] == b[axis]) ++axis;
          const int* low = a[axis] < b[axis] ? a : b;
          ev[e] = edge_vertex(i + low[0], j + low[1], k + low[2], axis);
        }
        for (int t = 0; pcl::triTable[cube][t] != -1; t += 3)
          faces.emplace_back(ev[pcl::triTable[cube][t]], ev[pcl::triTable[cube][t + 1]],
                             ev[pcl::triTable[cube][t + 2]]);
      }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t v = 0; v < verts.size(); ++v) m.V.row(static_cast<Eigen::Index>(v)) = verts[v].transpose();
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  // The tables' winding is fixed; make it outward (positive volume) whatever it is.
  if (m.num_faces() > 0 && m.SignedVolume() < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

}  // namespace

MeshResult BuildMesh(const OrientedCloud& cloud, const MeshOptions& o, int threads, const ProgressFn& progress,
                     const std::filesystem::path& source) {
  if (auto why = o.Check(); !why.empty()) throw UsageError("mesh options: " + why);
  if (cloud.size() < o.min_points)
    throw InputError(source, "too few points to mesh: " + std::to_string(cloud.size()) + " (at least " +
                                 std::to_string(o.min_points) + ")");
  if (cloud.normals.rows() != cloud.points.rows()) throw InputError(source, "points and normals differ in count");
  if (!cloud.points.allFinite() || !cloud.normals.allFinite())
    throw InputError(source, "non-finite point or normal");

  MeshResult r;
  auto t0 = std::chrono::steady_clock::now();
  auto lap = [&](const char* what) {
    const auto t1 = std::chrono::steady_clock::now();
    r.seconds.emplace_back(what, std::chrono::duration<double>(t1 - t0).count());
    t0 = t1;
  };
  const Grid g = SignedDistance(cloud, o, threads, progress);
  r.grid = {g.nx, g.ny, g.nz};
  lap("sdf");
  r.mesh = MarchingCubes(g);
  lap("marching_cubes");
  r.marching_cubes_faces = static_cast<size_t>(r.mesh.num_faces());
  if (r.mesh.num_faces() == 0) throw WorkError("mesh: marching cubes found no surface");
  const RepairReport rep = RepairMesh(&r.mesh, o.wrap_alpha_voxels * o.voxel_m, o.wrap_offset_voxels * o.voxel_m,
                                    /*self_intersections=*/false);  // marching cubes' surface has none
  r.components_removed = rep.components_removed;
  r.holes_filled = rep.holes_filled;
  r.alpha_wrapped = rep.alpha_wrapped;
  lap("repair");
  if (o.faces > 0 && r.mesh.num_faces() > o.faces) {
    const TriMesh before = r.mesh;
    DecimateMesh(&r.mesh, static_cast<size_t>(o.faces));
    // Decimation must not cost watertightness; keep the full mesh if it would.
    const MeshTopology dt = CheckMeshTopology(r.mesh, o.check_self_intersections);
    if (!dt.watertight() || dt.self_intersecting) {
      r.mesh = before;
      r.decimation_reverted = true;
    }
    lap("decimate");
  }
  Report(progress, 3, 3, "mesh");
  r.topology = CheckMeshTopology(r.mesh, o.check_self_intersections);
  lap("check");
  if (!r.topology.closed) throw WorkError("mesh: could not close the surface");
  r.area_m2 = r.mesh.Area();
  r.bounds = r.mesh.Bounds();
  try {
    const double volume = r.mesh.SignedVolume();
    const double density = o.mass_kg > 0 ? o.mass_kg / volume : o.density_kg_m3;
    r.mass = ComputeMassProperties(r.mesh, density);
  } catch (const ValueError& e) {
    throw WorkError(std::string("mesh: ") + e.what());
  }
  return r;
}

MeshTopology CheckMeshTopology(const TriMesh& mesh, bool self_intersections) {
  MeshTopology t;
  const Eigen::Index nf = mesh.num_faces(), nv = mesh.num_vertices();
  if (nf == 0) return t;
  // Directed edges: a closed, oriented 2-manifold uses each exactly once, with its reverse once.
  const EdgeTopology edges = CountEdges(mesh);
  const bool oriented_manifold_edges = edges.directed_once;
  const bool closed = edges.oriented();
  // Vertex manifoldness: the faces around each vertex form one fan (one cycle when closed).
  std::vector<std::vector<int>> around(static_cast<size_t>(nv));
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) >= 0 && mesh.F(f, k) < nv) around[static_cast<size_t>(mesh.F(f, k))].push_back(static_cast<int>(f));
  bool vertex_manifold = true;
  for (Eigen::Index v = 0; v < nv && vertex_manifold; ++v) {
    const auto& fs = around[static_cast<size_t>(v)];
    if (fs.empty()) continue;
    // Walk the fan from one face through the "next" vertex of each face.
    std::unordered_map<int, int> next;  // from the previous vertex to the face's next vertex
    for (int f : fs) {
      int k = 0;
      while (mesh.F(f, k) != v) ++k;
      next[mesh.F(f, (k + 1) % 3)] = mesh.F(f, (k + 2) % 3);
    }
    if (next.size() != fs.size()) {
      vertex_manifold = false;
      break;
    }
    if (!closed) continue;
    size_t steps = 0;
    const int start = next.begin()->first;
    int cur = start;
    do {
      auto it = next.find(cur);
      if (it == next.end()) break;
      cur = it->second;
      ++steps;
    } while (cur != start && steps <= fs.size());
    if (steps != fs.size() || cur != start) vertex_manifold = false;
  }
  t.closed = closed && oriented_manifold_edges;
  t.manifold = oriented_manifold_edges && vertex_manifold;
  t.outward = t.closed && t.manifold && mesh.SignedVolume() > 0;
  t.components = CountComponents(mesh);
  if (self_intersections) {
    t.self_intersections_checked = true;
    t.self_intersecting = DoesSelfIntersect(mesh);
  }
  return t;
}

nlohmann::json MeshResultToJson(const MeshResult& r) {
  auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json inertia = nlohmann::json::array();
  for (int i = 0; i < 3; ++i)
    inertia.push_back({r.mass.inertia(i, 0), r.mass.inertia(i, 1), r.mass.inertia(i, 2)});
  return {
      {"watertight", r.topology.watertight()},
      {"closed", r.topology.closed},
      {"manifold", r.topology.manifold},
      {"self_intersecting", r.topology.self_intersections_checked ? nlohmann::json(r.topology.self_intersecting)
                                                                  : nlohmann::json(nullptr)},
      {"outward", r.topology.outward},
      {"volume_m3", r.mass.volume_m3},
      {"area_m2", r.area_m2},
      {"center_of_mass", vec(r.mass.center_of_mass)},
      {"inertia", inertia},
      {"inertia_frame", "about the centre of mass, object axes (kg m^2)"},
      {"mass_kg", r.mass.mass_kg},
      {"density_kg_m3", r.mass.volume_m3 > 0 ? r.mass.mass_kg / r.mass.volume_m3 : 0.0},
      {"bounding_box", {{"min", vec(r.bounds.min())}, {"max", vec(r.bounds.max())}}},
      {"vertices", r.mesh.num_vertices()},
      {"faces", r.mesh.num_faces()},
      {"marching_cubes_faces", r.marching_cubes_faces},
      {"grid", {r.grid.x(), r.grid.y(), r.grid.z()}},
      {"components_removed", r.components_removed},
      {"holes_filled", r.holes_filled},
      {"alpha_wrapped", r.alpha_wrapped},
      {"decimation_reverted", r.decimation_reverted},
  };
}

}  // namespace gf
