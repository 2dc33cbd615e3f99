// Collision parts of a simulated object (collision_shapes.h) and MakeSimObject, which picks them.
#include "sim/collision_shapes.h"

#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>

#include "core/error.h"
#include "core/mesh_topology.h"
#include "sim/bullet_convert.h"

namespace gf {
namespace sim_internal {
namespace {

/// Vertex-clustering decimation on a grid of `cell` metres; drops faces that collapse.
TriMesh ClusterDecimate(const TriMesh& mesh, double cell) {
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff();
  std::map<std::array<int64_t, 3>, int> cell_index;
  std::vector<Eigen::RowVector3d> sum;
  std::vector<int> count;
  std::vector<int> remap(mesh.num_vertices());
  for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
    const Eigen::RowVector3d q = (mesh.V.row(i) - lo) / cell;
    const std::array<int64_t, 3> key{int64_t(std::floor(q.x())), int64_t(std::floor(q.y())),
                                     int64_t(std::floor(q.z()))};
    auto [it, inserted] = cell_index.emplace(key, int(sum.size()));
    if (inserted) {
      sum.push_back(Eigen::RowVector3d::Zero());
      count.push_back(0);
    }
    sum[it->second] += mesh.V.row(i);
    ++count[it->second];
    remap[i] = it->second;
  }
  TriMesh out;
  out.V.resize(sum.size(), 3);
  for (size_t c = 0; c < sum.size(); ++c) out.V.row(c) = sum[c] / count[c];
  std::vector<Eigen::Vector3i> faces;
  std::map<std::array<int, 3>, bool> seen;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3i t(remap[mesh.F(f, 0)], remap[mesh.F(f, 1)], remap[mesh.F(f, 2)]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    if (!seen.emplace(key, true).second) continue;
    faces.push_back(t);
  }
  out.F.resize(faces.size(), 3);
  for (size_t i = 0; i < faces.size(); ++i) out.F.row(i) = faces[i].transpose();
  return out;
}

/// The mesh decimated to about options.decimate_faces faces. The coarsest grid that keeps thin walls
/// apart is about the concavity tolerance; the cell grows from fine to that bound until the face
/// budget is met.
TriMesh DecimateForHacd(const TriMesh& mesh, const SimObjectOptions& o) {
  const double extent = mesh.Bounds().sizes().maxCoeff();
  TriMesh work = mesh;
  const double max_cell = 2.0 * o.hacd_concavity_m;
  for (double cell = extent / 400.0; work.num_faces() > o.decimate_faces && cell <= max_cell * 1.001;
       cell *= 1.25)
    work = ClusterDecimate(mesh, std::min(cell, max_cell));
  return work;
}

/// HACD's clusters of `work`, each as its hull's vertices with the hull's volume.
std::vector<std::pair<double, Eigen::MatrixX3d>> HacdClusters(const TriMesh& work, double extent,
                                                             const SimObjectOptions& o) {
  std::vector<HACD::Vec3<HACD::Real>> points(work.num_vertices());
  for (Eigen::Index i = 0; i < work.num_vertices(); ++i)
    points[i] = HACD::Vec3<HACD::Real>(work.V(i, 0), work.V(i, 1), work.V(i, 2));
  std::vector<HACD::Vec3<long>> triangles(work.num_faces());
  for (Eigen::Index f = 0; f < work.num_faces(); ++f)
    triangles[f] = HACD::Vec3<long>(work.F(f, 0), work.F(f, 1), work.F(f, 2));
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(1);
  hacd.SetNVerticesPerCH(size_t(o.hull_max_vertices));
  // HACD normalises the mesh so that its largest extent is its scale factor (1000).
  hacd.SetConcavity(o.hacd_concavity_m / extent * hacd.GetScaleFactor());
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  hacd.Compute();
  std::vector<std::pair<double, Eigen::MatrixX3d>> parts;
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    const size_t np = hacd.GetNPointsCH(c), nt = hacd.GetNTrianglesCH(c);
    std::vector<HACD::Vec3<HACD::Real>> ch_points(np);
    std::vector<HACD::Vec3<long>> ch_tris(nt);
    hacd.GetCH(c, ch_points.data(), ch_tris.data());
    Eigen::MatrixX3d P(np, 3);
    for (size_t i = 0; i < np; ++i) P.row(i) << ch_points[i].X(), ch_points[i].Y(), ch_points[i].Z();
    if (np < 4) continue;
    const TriMesh hull = ConvexHullMesh(P);
    parts.emplace_back(std::abs(hull.SignedVolume()), hull.V);
  }
  return parts;
}

// ---------------------------------------------------------------------------------------------
// Voxel solid

/// A regular grid of voxels of edge h centred on the mesh's bounds; filled[Index(i, j, k)].
struct VoxelGrid {
  double h = 0;
  Eigen::Vector3i n;
  Eigen::Vector3d origin;  ///< the low corner of voxel (0, 0, 0)
  std::vector<uint8_t> filled;
  size_t Index(int i, int j, int k) const { return (size_t(k) * n.y() + j) * n.x() + i; }
  double CentreZ(int k) const { return origin.z() + (k + 0.5) * h; }
};

VoxelGrid MakeGrid(const TriMesh& mesh, const SimObjectOptions& o) {
  const Eigen::AlignedBox3d box = mesh.Bounds();
  const Eigen::Vector3d size = box.sizes();
  VoxelGrid g;
  g.h = o.voxel_m > 0 ? o.voxel_m : std::min(0.003, size.maxCoeff() / 40);
  for (int k = 0; k < 3; ++k) g.n[k] = std::max(1, int(std::ceil(size[k] / g.h - 1e-9)));
  if (double(g.n.x()) * g.n.y() * g.n.z() > 64e6) throw ValueError("voxel grid too fine for this mesh");
  g.origin = box.min() - 0.5 * (g.n.cast<double>() * g.h - size);
  g.filled.assign(size_t(g.n.x()) * g.n.y() * g.n.z(), 0);
  return g;
}

/// For each vertical column of voxel centres (index j * n.x + i), the z of every face it crosses.
std::vector<std::vector<double>> ColumnCrossings(const TriMesh& mesh, const VoxelGrid& g) {
  const double h = g.h;
  const Eigen::Vector3i& n = g.n;
  const Eigen::Vector3d& origin = g.origin;
  // Column centres are nudged off the grid so that rays do not run exactly along mesh edges.
  const double nudge_x = 1.37e-4 * h, nudge_y = 2.91e-4 * h;
  std::vector<std::vector<double>> crossings(size_t(n.x()) * n.y());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertex(mesh.F(f, 0)), b = mesh.vertex(mesh.F(f, 1)), c = mesh.vertex(mesh.F(f, 2));
    const double x0 = std::min({a.x(), b.x(), c.x()}), x1 = std::max({a.x(), b.x(), c.x()});
    const double y0 = std::min({a.y(), b.y(), c.y()}), y1 = std::max({a.y(), b.y(), c.y()});
    const int i0 = std::max(0, int(std::floor((x0 - origin.x()) / h - 0.5)));
    const int i1 = std::min(n.x() - 1, int(std::ceil((x1 - origin.x()) / h - 0.5)));
    const int j0 = std::max(0, int(std::floor((y0 - origin.y()) / h - 0.5)));
    const int j1 = std::min(n.y() - 1, int(std::ceil((y1 - origin.y()) / h - 0.5)));
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-18) continue;  // vertical in z: rays graze it
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double px = origin.x() + (i + 0.5) * h + nudge_x, py = origin.y() + (j + 0.5) * h + nudge_y;
        const double u = ((b.x() - px) * (c.y() - py) - (c.x() - px) * (b.y() - py)) / det;
        const double v = ((c.x() - px) * (a.y() - py) - (a.x() - px) * (c.y() - py)) / det;
        const double w = 1 - u - v;
        if (u < 0 || v < 0 || w < 0) continue;
        crossings[size_t(j) * n.x() + i].push_back(u * a.z() + v * b.z() + w * c.z());
      }
  }
  return crossings;
}

/// Fills the voxels between successive pairs of crossings of each column (ray parity).
void FillByParity(std::vector<std::vector<double>> crossings, VoxelGrid* g) {
  const Eigen::Vector3i& n = g->n;
  for (int j = 0; j < n.y(); ++j)
    for (int i = 0; i < n.x(); ++i) {
      auto& zs = crossings[size_t(j) * n.x() + i];
      std::sort(zs.begin(), zs.end());
      for (size_t q = 0; q + 1 < zs.size(); q += 2) {
        bool any = false;
        for (int k = 0; k < n.z(); ++k) {
          const double z = g->CentreZ(k);
          if (z >= zs[q] && z <= zs[q + 1]) g->filled[g->Index(i, j, k)] = 1, any = true;
        }
        // A slab thinner than a voxel that misses every centre still gets its nearest voxel, so
        // thin bottoms and lids do not vanish.
        if (!any) {
          const int k = std::clamp(int(std::floor((0.5 * (zs[q] + zs[q + 1]) - g->origin.z()) / g->h)), 0, n.z() - 1);
          g->filled[g->Index(i, j, k)] = 1;
        }
      }
    }
}

/// A box of voxels: low corner (i, j, k) then high corner, inclusive.
using VoxelBox = std::array<int, 6>;

/// Greedy merge of the filled voxels into boxes: from each unclaimed filled voxel in scan order, grow
/// along axis order[0], then order[1], then order[2] while the next slab is filled and unclaimed.
std::vector<VoxelBox> MergeIntoBoxes(const VoxelGrid& g, const int order[3]) {
  const Eigen::Vector3i& n = g.n;
  std::vector<uint8_t> claimed(g.filled.size(), 0);
  auto free_filled = [&](const std::array<int, 3>& q) {
    const size_t id = g.Index(q[0], q[1], q[2]);
    return g.filled[id] && !claimed[id];
  };
  std::vector<VoxelBox> boxes;
  std::array<int, 3> q;
  for (q[2] = 0; q[2] < n.z(); ++q[2])
    for (q[1] = 0; q[1] < n.y(); ++q[1])
      for (q[0] = 0; q[0] < n.x(); ++q[0]) {
        if (!free_filled(q)) continue;
        std::array<int, 3> lo = q, hi = q;
        for (int step = 0; step < 3; ++step) {
          const int a = order[step], b = (a + 1) % 3, c = (a + 2) % 3;
          while (hi[a] + 1 < n[a]) {
            // Grow while the next slab (over the current extents of the other axes) is free.
            std::array<int, 3> r;
            bool ok = true;
            r[a] = hi[a] + 1;
            for (r[b] = lo[b]; ok && r[b] <= hi[b]; ++r[b])
              for (r[c] = lo[c]; ok && r[c] <= hi[c]; ++r[c]) ok = free_filled(r);
            if (!ok) break;
            ++hi[a];
          }
        }
        std::array<int, 3> r;
        for (r[2] = lo[2]; r[2] <= hi[2]; ++r[2])
          for (r[1] = lo[1]; r[1] <= hi[1]; ++r[1])
            for (r[0] = lo[0]; r[0] <= hi[0]; ++r[0]) claimed[g.Index(r[0], r[1], r[2])] = 1;
        boxes.push_back({lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]});
      }
  return boxes;
}

/// The merge over all six axis orders that gives the fewest boxes (thin vertical walls merge best
/// along z first); the first such order on a tie.
std::vector<VoxelBox> FewestBoxes(const VoxelGrid& g) {
  std::vector<VoxelBox> best;
  const int orders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& order : orders) {
    std::vector<VoxelBox> boxes = MergeIntoBoxes(g, order);
    if (best.empty() || boxes.size() < best.size()) best = std::move(boxes);
  }
  return best;
}

/// The 8 corners of each box (object frame).
std::vector<Eigen::MatrixX3d> BoxCorners(const VoxelGrid& g, const std::vector<VoxelBox>& boxes) {
  std::vector<Eigen::MatrixX3d> parts;
  for (const auto& b : boxes) {
    const Eigen::Vector3d lo = g.origin + g.h * Eigen::Vector3d(b[0], b[1], b[2]);
    const Eigen::Vector3d hi = g.origin + g.h * Eigen::Vector3d(b[3] + 1, b[4] + 1, b[5] + 1);
    Eigen::MatrixX3d P(8, 3);
    for (int c = 0; c < 8; ++c)
      P.row(c) << (c & 1 ? hi.x() : lo.x()), (c & 2 ? hi.y() : lo.y()), (c & 4 ? hi.z() : lo.z());
    parts.push_back(P);
  }
  return parts;
}

}  // namespace

TriMesh ConvexHullMesh(const Eigen::MatrixX3d& points) {
  TriMesh hull;
  if (points.rows() < 4) return hull;
  std::vector<double> coords(points.rows() * 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points(i, k);
  btConvexHullComputer computer;
  computer.compute(coords.data(), int(3 * sizeof(double)), int(points.rows()), 0, 0);
  hull.V.resize(computer.vertices.size(), 3);
  for (int i = 0; i < computer.vertices.size(); ++i) hull.V.row(i) = ToEigen(computer.vertices[i]).transpose();
  std::vector<Eigen::Vector3i> tris;
  for (int f = 0; f < computer.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const int v0 = first->getSourceVertex();
    const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
    while (e->getTargetVertex() != v0) {
      tris.emplace_back(v0, e->getSourceVertex(), e->getTargetVertex());
      e = e->getNextEdgeOfFace();
    }
  }
  hull.F.resize(tris.size(), 3);
  for (size_t i = 0; i < tris.size(); ++i) hull.F.row(i) = tris[i].transpose();
  if (hull.SignedVolume() < 0) hull.F.col(1).swap(hull.F.col(2));
  return hull;
}

Eigen::MatrixX3d FarthestPoints(const Eigen::MatrixX3d& points, int max_points) {
  const Eigen::Index n = points.rows();
  if (n <= max_points) return points;
  const Eigen::RowVector3d centroid = points.colwise().mean();
  Eigen::VectorXd dist = (points.rowwise() - centroid).rowwise().squaredNorm();
  std::vector<Eigen::Index> chosen;
  Eigen::Index next;
  dist.maxCoeff(&next);
  dist.setConstant(std::numeric_limits<double>::infinity());
  for (int k = 0; k < max_points; ++k) {
    chosen.push_back(next);
    dist = dist.cwiseMin((points.rowwise() - points.row(next)).rowwise().squaredNorm());
    dist.maxCoeff(&next);
  }
  Eigen::MatrixX3d out(chosen.size(), 3);
  for (size_t i = 0; i < chosen.size(); ++i) out.row(i) = points.row(chosen[i]);
  return out;
}

std::vector<Eigen::MatrixX3d> HacdParts(const TriMesh& mesh, const SimObjectOptions& o) {
  const double extent = mesh.Bounds().sizes().maxCoeff();
  auto parts = HacdClusters(DecimateForHacd(mesh, o), extent, o);
  // Keep the largest parts when HACD returns more than allowed.
  std::stable_sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (int(parts.size()) > o.hacd_max_parts) parts.resize(o.hacd_max_parts);
  std::vector<Eigen::MatrixX3d> out;
  for (auto& p : parts) out.push_back(FarthestPoints(p.second, o.hull_max_vertices));
  return out;
}

std::vector<Eigen::MatrixX3d> VoxelParts(const TriMesh& mesh, const SimObjectOptions& o) {
  VoxelGrid grid = MakeGrid(mesh, o);
  FillByParity(ColumnCrossings(mesh, grid), &grid);
  return BoxCorners(grid, FewestBoxes(grid));
}

namespace {

/// The volume of the mesh's hull. @throws ValueError when the hull encloses none.
double HullVolume(const TriMesh& mesh, const TriMesh& hull) {
  const double hull_volume = hull.num_faces() ? hull.SignedVolume() : 0.0;
  const double extent = mesh.Bounds().sizes().maxCoeff();
  if (!(hull_volume > 1e-9 * extent * extent * extent) || !(hull_volume > 1e-12))
    throw ValueError("mesh encloses no volume (flat or degenerate)");
  return hull_volume;
}

/// Mass properties from the mesh itself when it is closed (turned outward if inside out), else from
/// its hull; the mass from options.mass_kg or the density. Sets obj->convexity of a closed mesh.
void SetMass(SimObject* obj, const TriMesh& hull, double hull_volume, const SimObjectOptions& o) {
  const bool closed = CountEdges(obj->mesh).closed();
  double volume = closed ? obj->mesh.SignedVolume() : 0.0;
  if (closed && volume < 0) {  // inside out
    obj->mesh.F.col(1).swap(obj->mesh.F.col(2));
    volume = -volume;
  }
  obj->watertight_mass = closed && volume > 1e-3 * hull_volume;
  const TriMesh& mass_mesh = obj->watertight_mass ? obj->mesh : hull;
  obj->mass = ComputeMassProperties(mass_mesh, 1.0);
  const double mass = o.mass_kg > 0 ? o.mass_kg : o.density_kg_m3 * obj->mass.volume_m3;
  obj->mass.inertia *= mass / obj->mass.mass_kg;
  obj->mass.mass_kg = mass;
  obj->convexity = obj->watertight_mass ? std::min(1.0, volume / hull_volume) : 0.0;
}

/// Resolves options.collision ("auto" by the convexity) and computes the convex parts.
void ChooseCollision(SimObject* obj, const TriMesh& hull, double hull_volume, const SimObjectOptions& o) {
  obj->collision = o.collision;
  if (obj->collision == ObjectCollision::kAuto && !obj->watertight_mass) {
    // An open mesh has no volume of its own: estimate its convexity from its voxel solid (ray
    // parity, right where the holes are small); a mesh too open for that is taken by its hull.
    auto parts = VoxelParts(obj->mesh, o);
    double voxel_volume = 0;
    for (const auto& P : parts) voxel_volume += (P.colwise().maxCoeff() - P.colwise().minCoeff()).prod();
    obj->convexity = std::min(1.0, voxel_volume / hull_volume);
    if (obj->convexity < o.convexity_threshold && obj->convexity > 0.2) {
      obj->collision = ObjectCollision::kVoxel;
      obj->convex_parts = std::move(parts);
    } else {
      obj->collision = ObjectCollision::kConvex;
    }
  }
  if (obj->collision == ObjectCollision::kAuto) obj->collision = obj->convexity >= o.convexity_threshold ? ObjectCollision::kConvex : ObjectCollision::kVoxel;
  if (obj->collision == ObjectCollision::kVoxel && obj->convex_parts.empty()) obj->convex_parts = VoxelParts(obj->mesh, o);
  if (obj->collision == ObjectCollision::kVoxel && obj->convex_parts.empty())
    throw ValueError("the mesh's voxel solid is empty (open mesh?): use collision convex or gimpact");
  if (obj->collision == ObjectCollision::kConvex) obj->convex_parts.push_back(FarthestPoints(hull.V, o.hull_max_vertices));
  if (obj->collision == ObjectCollision::kHacd) {
    obj->convex_parts = HacdParts(obj->mesh, o);
    if (obj->convex_parts.empty()) throw WorkError("HACD found no convex parts");
  }
}

}  // namespace
}  // namespace sim_internal

SimObject MakeSimObject(const TriMesh& mesh, const SimObjectOptions& o) {
  using namespace sim_internal;
  if (auto why = o.Check(); !why.empty()) throw UsageError(why);
  if (mesh.num_faces() == 0 || mesh.num_vertices() < 4) throw ValueError("mesh has no triangles");
  SimObject obj;
  obj.mesh = mesh;
  const TriMesh hull = ConvexHullMesh(mesh.V);
  const double hull_volume = HullVolume(mesh, hull);
  SetMass(&obj, hull, hull_volume, o);
  ChooseCollision(&obj, hull, hull_volume, o);
  return obj;
}

}  // namespace gf
