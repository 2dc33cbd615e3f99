#include "objects/sdf_mesher.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/facets_in_complex_3_to_triangle_mesh.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/make_mesh_3.h>

#include <stdexcept>

namespace gf::internal {
namespace {

// Mesh_3 rather than the older Surface_mesher: Mesh_3 orders its refinement by time stamps, not by
// memory addresses, so the same parameters always give the same mesh.
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point3 = Kernel::Point_3;
using FT = Kernel::FT;
using Domain = CGAL::Labeled_mesh_domain_3<Kernel>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;

}  // namespace

TriMesh MeshImplicit(const Sdf& sdf, const ImplicitMeshParams& params) {
  if (!(sdf(params.inside_point) < 0)) throw std::runtime_error("implicit mesher: start point is not inside");
  CGAL::Random rng(static_cast<unsigned int>(params.seed));
  const Point3 c(params.inside_point.x(), params.inside_point.y(), params.inside_point.z());
  auto function = [&sdf](const Point3& p) -> FT { return sdf(Eigen::Vector3d(p.x(), p.y(), p.z())); };
  namespace np = CGAL::parameters;
  Domain domain = Domain::create_implicit_mesh_domain(
      function, Kernel::Sphere_3(c, params.bound_radius_m * params.bound_radius_m),
      np::relative_error_bound = 1e-6, np::p_rng = &rng);
  Criteria criteria(np::facet_angle = params.angle_deg, np::facet_size = params.facet_size_m,
                    np::facet_distance = params.distance_m);
  CGAL::get_default_random() = CGAL::Random(static_cast<unsigned int>(params.seed));
  const C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, np::no_perturb(), np::no_exude(), np::manifold());
  CGAL::Surface_mesh<Point3> sm;
  CGAL::facets_in_complex_3_to_triangle_mesh(c3t3, sm);
  if (sm.number_of_faces() == 0) throw std::runtime_error("implicit mesher: empty surface");
  TriMesh mesh;
  mesh.V.resize(sm.number_of_vertices(), 3);
  std::vector<int> index(sm.num_vertices(), -1);
  int n = 0;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    index[v.idx()] = n;
    mesh.V.row(n++) << p.x(), p.y(), p.z();
  }
  mesh.F.resize(sm.number_of_faces(), 3);
  int f = 0;
  for (auto face : sm.faces()) {
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(face), sm)) {
      if (k < 3) mesh.F(f, k) = index[v.idx()];
      ++k;
    }
    if (k != 3) throw std::runtime_error("implicit mesher: non-triangle face");
    ++f;
  }
  if (mesh.SignedVolume() < 0) mesh.F.col(1).swap(mesh.F.col(2));
  return mesh;
}

}  // namespace gf::internal
