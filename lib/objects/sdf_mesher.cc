#include "objects/sdf_mesher.h"

#include <CGAL/Complex_2_in_triangulation_3.h>
#include <CGAL/IO/facets_in_complex_2_to_triangle_mesh.h>
#include <CGAL/Implicit_surface_3.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_default_triangulation_3.h>
#include <CGAL/make_surface_mesh.h>

#include <stdexcept>

namespace gf::internal {
namespace {

using Tr = CGAL::Surface_mesh_default_triangulation_3;
using C2t3 = CGAL::Complex_2_in_triangulation_3<Tr>;
using GT = Tr::Geom_traits;
using Point3 = GT::Point_3;
using FT = GT::FT;

struct SdfFunction {
  const Sdf* sdf;
  FT operator()(const Point3& p) const {
    return (*sdf)(Eigen::Vector3d(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())));
  }
};

}  // namespace

TriMesh MeshImplicit(const Sdf& sdf, const ImplicitMeshParams& params) {
  if (!(sdf(params.inside_point) < 0)) throw std::runtime_error("implicit mesher: start point is not inside");
  // The oracle draws its initial points from CGAL's thread-local default generator; seeding it makes
  // the mesh a function of the parameters alone.
  CGAL::get_default_random() = CGAL::Random(static_cast<unsigned int>(params.seed));
  Tr tr;
  C2t3 c2t3(tr);
  const Point3 c(params.inside_point.x(), params.inside_point.y(), params.inside_point.z());
  using Surface = CGAL::Implicit_surface_3<GT, SdfFunction>;
  Surface surface(SdfFunction{&sdf}, GT::Sphere_3(c, params.bound_radius_m * params.bound_radius_m),
                  1e-7);
  CGAL::Surface_mesh_default_criteria_3<Tr> criteria(params.angle_deg, params.facet_size_m, params.distance_m);
  CGAL::make_surface_mesh(c2t3, surface, criteria, CGAL::Manifold_tag(), 40);
  CGAL::Surface_mesh<Point3> sm;
  CGAL::facets_in_complex_2_to_triangle_mesh(c2t3, sm);
  if (sm.number_of_faces() == 0) throw std::runtime_error("implicit mesher: empty surface");
  TriMesh mesh;
  mesh.V.resize(sm.number_of_vertices(), 3);
  std::vector<int> index(sm.num_vertices(), -1);
  int n = 0;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    index[v.idx()] = n;
    mesh.V.row(n++) << CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z());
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
