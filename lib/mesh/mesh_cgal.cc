// Every CGAL template of gf_mesh lives in this one file (CGAL compiles are slow).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>
#include <CGAL/alpha_wrap_3.h>
#include <CGAL/boost/graph/helpers.h>

#include <CGAL/property_map.h>

#include <array>
#include <vector>

#include "core/parallel.h"
#include "mesh/mesh.h"

namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;

namespace gf {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;

// Through a polygon soup, so triangle soups, duplicated vertices and inconsistent orientation (any
// user mesh) are merged and oriented before the half-edge structure is built.
SurfaceMesh ToSurfaceMesh(const TriMesh& m) {
  std::vector<Point> points(static_cast<size_t>(m.num_vertices()));
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) points[static_cast<size_t>(v)] = Point(m.V(v, 0), m.V(v, 1), m.V(v, 2));
  std::vector<std::array<size_t, 3>> polygons(static_cast<size_t>(m.num_faces()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    polygons[static_cast<size_t>(f)] = {static_cast<size_t>(m.F(f, 0)), static_cast<size_t>(m.F(f, 1)),
                                        static_cast<size_t>(m.F(f, 2))};
  PMP::repair_polygon_soup(points, polygons);
  PMP::orient_polygon_soup(points, polygons);
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
  return sm;
}

TriMesh FromSurfaceMesh(const SurfaceMesh& sm) {
  TriMesh m;
  std::vector<int> index(sm.num_vertices() + sm.number_of_removed_vertices(), -1);
  m.V.resize(static_cast<Eigen::Index>(sm.number_of_vertices()), 3);
  int n = 0;
  for (auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    m.V.row(n) << p.x(), p.y(), p.z();
    index[v.idx()] = n++;
  }
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(sm.number_of_faces());
  for (auto f : sm.faces()) {
    std::vector<int> ids;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) ids.push_back(index[v.idx()]);
    for (size_t k = 1; k + 1 < ids.size(); ++k) faces.emplace_back(ids[0], ids[k], ids[k + 1]);  // fan
  }
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  return m;
}

}  // namespace

bool DoesSelfIntersect(const TriMesh& mesh) {
  if (mesh.num_faces() == 0) return false;
  return PMP::does_self_intersect(ToSurfaceMesh(mesh));
}

RepairReport RepairMesh(TriMesh* mesh, double wrap_alpha_m, double wrap_offset_m, bool self_intersections) {
  RepairReport rep;
  SurfaceMesh sm = ToSurfaceMesh(*mesh);
  // The soup conversion already split non-manifold vertices.
  rep.components_removed = PMP::keep_largest_connected_components(sm, 1);
  sm.collect_garbage();
  // Fill every hole (border cycle) with a refined patch.
  std::vector<SurfaceMesh::Halfedge_index> borders;
  PMP::extract_boundary_cycles(sm, std::back_inserter(borders));
  for (auto h : borders) {
    std::vector<SurfaceMesh::Face_index> new_faces;
    std::vector<SurfaceMesh::Vertex_index> new_vertices;
    PMP::triangulate_and_refine_hole(sm, h, std::back_inserter(new_faces), std::back_inserter(new_vertices));
    if (!new_faces.empty()) ++rep.holes_filled;
  }
  *mesh = FromSurfaceMesh(sm);
  MeshTopology t = CheckMeshTopology(*mesh, self_intersections);
  if (t.closed && t.manifold && !t.outward && mesh->SignedVolume() < 0) {
    mesh->F.col(1).swap(mesh->F.col(2));
    t = CheckMeshTopology(*mesh, self_intersections);
  }
  if (t.watertight() && !t.self_intersecting) return rep;
  // Alpha wrapping always yields a watertight, oriented 2-manifold without self-intersections.
  SurfaceMesh wrap;
  CGAL::alpha_wrap_3(sm, wrap_alpha_m, wrap_offset_m, wrap);
  sm = std::move(wrap);
  rep.alpha_wrapped = true;
  if (CGAL::is_closed(sm) && !PMP::is_outward_oriented(sm)) PMP::reverse_face_orientations(sm);
  *mesh = FromSurfaceMesh(sm);
  return rep;
}

void DecimateMesh(TriMesh* mesh, size_t faces) {
  SurfaceMesh sm = ToSurfaceMesh(*mesh);
  if (sm.number_of_faces() <= faces) return;
  // A closed triangle mesh has 3/2 edges per face.
  SMS::Count_stop_predicate<SurfaceMesh> stop(faces * 3 / 2);
  // Lindstrom-Turk first (shape preserving); its placement is undefined on exactly flat patches, so a
  // second pass collapses the shortest edges to their midpoints. Both refuse collapses that flip normals.
  SMS::edge_collapse(sm, stop,
                     CGAL::parameters::get_cost(SMS::LindstromTurk_cost<SurfaceMesh>())
                         .get_placement(SMS::Bounded_normal_change_placement<SMS::LindstromTurk_placement<SurfaceMesh>>()));
  sm.collect_garbage();
  if (sm.number_of_faces() > faces * 21 / 20) {
    SMS::edge_collapse(sm, stop,
                       CGAL::parameters::get_cost(SMS::Edge_length_cost<SurfaceMesh>())
                           .get_placement(SMS::Bounded_normal_change_placement<SMS::Midpoint_placement<SurfaceMesh>>()));
  }
  sm.collect_garbage();
  *mesh = FromSurfaceMesh(sm);
}

std::vector<double> DistancesToMesh(const TriMesh& mesh, const Eigen::MatrixX3d& points, int threads) {
  using KS = CGAL::Simple_cartesian<double>;
  using Tri = KS::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<KS, std::vector<Tri>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<KS, Primitive>>;
  std::vector<Tri> tris;
  tris.reserve(static_cast<size_t>(mesh.num_faces()));
  auto P = [&](int v) { return KS::Point_3(mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2)); };
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Tri t(P(mesh.F(f, 0)), P(mesh.F(f, 1)), P(mesh.F(f, 2)));
    if (!t.is_degenerate()) tris.push_back(t);
  }
  std::vector<double> d(static_cast<size_t>(points.rows()), std::numeric_limits<double>::infinity());
  if (tris.empty()) return d;
  Tree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();
  const size_t n = d.size(), block = 4096;
  ParallelFor((n + block - 1) / block, threads, [&](size_t b) {
    for (size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
      const Eigen::Index r = static_cast<Eigen::Index>(i);
      d[i] = std::sqrt(tree.squared_distance(KS::Point_3(points(r, 0), points(r, 1), points(r, 2))));
    }
  });
  return d;
}

}  // namespace gf
