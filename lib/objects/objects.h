// Procedural object meshes in the object frame (DESIGN.md): resting on z = 0, centred on the z axis,
// metres. Every mesh made here is closed, manifold and outward-oriented (each edge shared by exactly
// two faces, in opposite directions; positive volume), so later stages can rely on mass properties.
//
// Families: the five YCB boxes of the paper (published sizes, small rounded edges), and parametric
// boxes, cylinders/cans, mugs (body, cavity open at the top, handle) and shoe-like shapes (sole, upper,
// an open mouth). Object specs (configs/objects/*.yaml, datasets/<name>/objects.yaml) name a family,
// its parameters (fixed numbers or [lo, hi] ranges drawn per seed), the mass and the category.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/options.h"

namespace gf {

/// The YCB boxes of the paper: "cracker", "sugar", "pudding", "gelatin", "potted_meat".
std::vector<std::string> YcbBoxNames();
/// Extents (x thinnest, y, z height as the box stands) in metres. @throws ValueError.
Eigen::Vector3d YcbBoxSize(const std::string& name);
/// Published mass in kg. @throws ValueError for an unknown name.
double YcbBoxMassKg(const std::string& name);
/// The named YCB box with 3 mm rounded edges. @throws ValueError for an unknown name.
TriMesh MakeYcbBox(const std::string& name);

/// A box of extents `size_m` (x, y, z) whose edges and corners are rounded with `edge_radius_m`
/// (0 <= r < half the smallest extent). `resolution_m` is the target triangle edge on flat faces.
TriMesh MakeRoundedBox(const Eigen::Vector3d& size_m, double edge_radius_m, double resolution_m = 0.004);

/// An upright cylinder (can) of `radius_m` and `height_m` with its rim edges rounded by
/// `edge_radius_m` (>= 0, < radius and < height / 2).
TriMesh MakeCylinder(double radius_m, double height_m, double edge_radius_m = 0.002,
                     double resolution_m = 0.004);

/// A mug: cylindrical body with a closed bottom, a cavity open at the top, and a C-shaped handle on
/// the +x side. The defaults make a typical mug, wider (90 mm) than the Robotiq 2F-85's 85 mm stroke,
/// so it can only be grasped by the rim, the wall or the handle.
struct MugParams {
  double outer_radius_m = 0.045;   ///< body outer radius
  double height_m = 0.100;         ///< body height (rim at z = height)
  double wall_m = 0.005;           ///< wall thickness
  double bottom_m = 0.008;         ///< bottom thickness
  double handle_radius_m = 0.032;  ///< radius of the handle's centre line (a circle in the xz plane)
  double handle_tube_m = 0.006;    ///< radius of the handle's cross-section
  double handle_offset_m = 0.012;  ///< how far the handle's centre-line circle sits outside the wall
  /// Where the handle is, about the body's axis from +x (deg): real mugs come in any orientation, so a
  /// category rule must find the handle rather than assume +x.
  double handle_azimuth_deg = 0;
  double edge_radius_m = 0.002;    ///< fillet of the rim and bottom edges
  double resolution_m = 0.004;     ///< target triangle size
};
TriMesh MakeMug(const MugParams& params = {});

/// A shoe-like shape along +x (toe at +x): a flat sole, a closed upper (low at the toe, high at the
/// heel) and an open mouth at the top rear leading into the hollow inside. Round the mouth the upper
/// is a padded collar, as a real shoe's: from the top down to collar_m below it the wall is solid out
/// to the mouth, whose edge is a vertical inner face (a gripper's inner finger in the mouth closes on
/// it against the wall's outer face); below the collar the inside widens to the 6 mm upper.
struct ShoeParams {
  double length_m = 0.26;
  double width_m = 0.095;
  double sole_m = 0.022;        ///< sole thickness
  double heel_height_m = 0.12;  ///< total height at the heel collar
  double toe_height_m = 0.065;  ///< total height over the toe box
  double wall_m = 0.006;        ///< upper thickness
  double mouth_length_m = 0.10; ///< length of the opening along x (at the rear)
  double mouth_width_m = 0.065; ///< width of the opening along y
  double collar_m = 0.035;      ///< depth of the padded collar below the top (m), 0 = none
  double resolution_m = 0.005;  ///< target triangle size
};
TriMesh MakeShoe(const ShoeParams& params = {});

/// One object of a spec file. A parameter is a fixed number (`[v]`) or a range (`[lo, hi]`) drawn
/// uniformly per (seed, object name, parameter name); so is `mass_kg`.
struct ObjectSpec {
  std::string name;      ///< output name (file stem); with count > 1, "<name>_<i>" (3 digits)
  std::string family;    ///< "ycb_box", "box", "cylinder", "mug", "shoe"
  std::string category;  ///< for exemplar rules: "box", "can", "mug", "shoe"... (default: the family)
  std::map<std::string, std::vector<double>> parameters;  ///< family parameter -> [v] or [lo, hi]
  std::vector<double> mass_kg;  ///< [v] or [lo, hi]; empty for ycb_box = the published mass
  int count = 1;                ///< instances drawn from the ranges
};

/// Reads a spec file: a YAML list of {name, family, category, parameters: {key: v | [lo, hi]},
/// mass_kg, count}. @throws InputError naming the file for a missing or unknown key, an unknown family
/// or parameter, or a bad range.
std::vector<ObjectSpec> LoadObjectSpecs(const std::filesystem::path& file);

/// A spec file given by name ("ycb_boxes" -> configs/objects/ycb_boxes.yaml) or by path.
std::filesystem::path FindObjectSpecFile(const std::string& name_or_path);

/// One generated object.
struct GeneratedObject {
  std::string name;
  std::string family;
  std::string category;
  double mass_kg = 0;
  std::map<std::string, double> parameters;  ///< the values drawn
  TriMesh mesh;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();  ///< bounding-box extents
  double volume_m3 = 0;
};

/// The `index`-th instance (0..count-1) of `spec` for `seed`. @throws ValueError for
/// parameters out of their valid range.
GeneratedObject MakeObject(const ObjectSpec& spec, uint64_t seed, int index = 0);

/// Parameters of each family with their defaults, for --help and spec checking.
std::map<std::string, double> FamilyDefaults(const std::string& family);

/// Options of `graspforge objects`.
struct ObjectsOptions {
  /// Spec file by name (configs/objects/<name>.yaml) or path.
  std::string spec = "ycb_boxes";
  /// Only the objects with these spec names (empty = all).
  std::vector<std::string> only;

  void Serialize(OptionsVisitor* v) {
    v->Visit("spec", &spec, "object spec file: a name in configs/objects/ or a path");
    v->Visit("only", &only, "only these spec names (empty = all)");
  }
  std::string Check() const { return spec.empty() ? "spec must not be empty" : ""; }
};

/// Mesh validity figures used by the tests and the objects command.
struct MeshCheck {
  bool closed = false;       ///< every edge has exactly two incident faces
  bool oriented = false;     ///< those two faces traverse it in opposite directions
  size_t boundary_edges = 0;
  size_t non_manifold_edges = 0;
  size_t components = 0;
  double volume_m3 = 0;      ///< signed
};
MeshCheck CheckMesh(const TriMesh& mesh);

}  // namespace gf
