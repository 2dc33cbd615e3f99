// Watertight object models from fused oriented clouds (the paper's marching cubes step): the cloud
// becomes a signed distance grid (each point's tangent plane splatted into the voxels around it,
// Gaussian weighted; far voxels take the sign of their nearest point's plane), the unseen underside
// is closed by intersecting with the half-space above the turntable (a flat base), and marching cubes
// (PCL's tables, vertices shared along grid edges) extracts the surface. CGAL Polygon Mesh Processing
// then keeps the main component, fills holes, checks manifoldness, watertightness and orientation
// (CGAL alpha wrapping is the fallback when repair fails) and decimates to a face budget.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"
#include "core/progress.h"
#include "core/surface_sampling.h"  // SampleSurface, for users of meshes made here
#include "io/cloud_io.h"

namespace gf {

struct MeshOptions {
  /// Signed distance grid voxel edge (m), > 0.
  double voxel_m = 0.002;
  /// Each point informs voxels within this many voxels of it (Gaussian of sigma 1 voxel), >= 1.
  double splat_radius_voxels = 2.0;
  /// Close the underside with a flat base at z = base_z_m (objects stand on the turntable).
  bool flat_base = true;
  double base_z_m = 0.0;
  /// Target face count after decimation; 0 keeps marching cubes' resolution.
  int faces = 0;
  /// Mass properties: a given mass (kg, > 0) sets the density; otherwise density_kg_m3 is used.
  double mass_kg = 0.0;
  double density_kg_m3 = 1000.0;
  /// Fewer points than this is an input error.
  int min_points = 200;
  /// Also check the final mesh for self-intersections (CGAL, exact; slow on large flat meshes).
  bool check_self_intersections = true;
  /// Alpha wrapping fallback: alpha and offset in voxels.
  double wrap_alpha_voxels = 2.0;
  double wrap_offset_voxels = 0.25;

  void Serialize(OptionsVisitor* v);
  /// Empty when valid, else the reason.
  std::string Check() const;
};

/// Topology figures of a triangle mesh (CGAL).
struct MeshTopology {
  bool closed = false;             ///< no border edges
  bool manifold = false;           ///< every edge has two faces and every vertex one fan
  bool outward = false;            ///< bounds a volume with normals pointing out
  size_t components = 0;
  bool self_intersections_checked = false;
  bool self_intersecting = false;  ///< meaningful when checked
  /// Closed, 2-manifold and consistently oriented outward (self-intersections are reported apart).
  bool watertight() const { return closed && manifold && outward; }
};

struct MeshResult {
  TriMesh mesh;
  MeshTopology topology;
  MassProperties mass;
  double area_m2 = 0;
  Eigen::AlignedBox3d bounds;
  Eigen::Vector3i grid = Eigen::Vector3i::Zero();
  size_t marching_cubes_faces = 0;
  size_t components_removed = 0;
  size_t holes_filled = 0;
  bool alpha_wrapped = false;  ///< repair failed and the mesh is CGAL's alpha wrap of it
  bool decimation_reverted = false;  ///< decimation broke watertightness; the full mesh was kept
  /// Wall time of each step (s): sdf, marching_cubes, repair, decimate, check.
  std::vector<std::pair<std::string, double>> seconds;
};

/// Meshes an oriented cloud (object frame, outward normals). `source` names the cloud in errors.
/// @throws InputError when the cloud has fewer than min_points points or non-finite values;
/// WorkError when no closed mesh comes out.
MeshResult BuildMesh(const OrientedCloud& cloud, const MeshOptions& options, int threads = 0,
                     const ProgressFn& progress = {}, const std::filesystem::path& source = "cloud");

/// mesh.json (DESIGN.md): watertight, volume_m3, area_m2, center_of_mass, inertia, mass_kg, plus the
/// bounding box, density and the repair figures.
nlohmann::json MeshResultToJson(const MeshResult& result);

// --- CGAL-backed mesh utilities (mesh_cgal.cc), usable on any triangle mesh ---

/// Topology of `mesh` as given (its vertex indices; no merging): edge and vertex manifoldness,
/// closedness, consistent outward orientation, components; self-intersections by CGAL when asked.
MeshTopology CheckMeshTopology(const TriMesh& mesh, bool self_intersections = true);
/// CGAL's does_self_intersect.
bool DoesSelfIntersect(const TriMesh& mesh);

struct RepairReport {
  size_t components_removed = 0;
  size_t holes_filled = 0;
  bool alpha_wrapped = false;
};
/// Keeps the largest component, fills holes, orients outward; if the result is still not
/// watertight (or self-intersects, when checked), replaces it by its alpha wrap (alpha and offset in
/// metres).
RepairReport RepairMesh(TriMesh* mesh, double wrap_alpha_m, double wrap_offset_m, bool self_intersections = true);

/// Edge-collapse decimation to about `faces` faces (CGAL Surface_mesh_simplification).
void DecimateMesh(TriMesh* mesh, size_t faces);

/// Unsigned distance from each point to the nearest point of the mesh surface (CGAL AABB tree).
std::vector<double> DistancesToMesh(const TriMesh& mesh, const Eigen::MatrixX3d& points, int threads = 0);

}  // namespace gf
