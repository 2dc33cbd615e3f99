// Mesh files of any format assimp reads (OBJ, PLY, STL, OFF, DAE, glTF...), with the unit and
// up-axis conversions users' meshes need. Every stage that takes a mesh loads it through here.
#pragma once

#include <filesystem>
#include <string>

#include "core/mesh.h"
#include "core/options.h"

namespace gf {

/// A mesh file's up axis: z as graspforge, or y as most DCC tools write.
enum class UpAxis { kZ, kY };
inline constexpr EnumNames<UpAxis, 2> kUpAxisNames{{{UpAxis::kZ, "z"}, {UpAxis::kY, "y"}}};

struct MeshLoadOptions {
  /// Multiplies every coordinate, e.g. 0.01 for a mesh in centimetres. > 0. Default 1 (metres).
  double scale = 1.0;
  /// The file's up axis; y rotates +90 deg about x (UpAxisToZ).
  UpAxis up = UpAxis::kZ;
  /// Move the mesh so that it rests on z = 0 centred on the z axis (its bounding box centre in x, y).
  bool recenter = false;

  void Serialize(OptionsVisitor* v) {
    v->Visit("scale", &scale, "multiplies coordinates (0.01 for centimetres)", Above(0));
    v->VisitEnum("up", &up, "up axis of the file", kUpAxisNames);
    v->Visit("recenter", &recenter, "rest the mesh on z = 0, centred on the z axis");
  }
  /// Empty when valid, else the reason.
  std::string Check() const;
};

/// The rotation LoadMesh applies to a file with up axis `up` (T_obj_file, before the scale): +90 deg
/// about x for y up, so that the file's +y becomes the object's +z.
Eigen::Isometry3d UpAxisToZ(UpAxis up);

struct MeshLoadReport {
  size_t faces_read = 0;
  size_t degenerate_faces_removed = 0;
};

/// Loads every triangle of every mesh in the file (node transforms applied, identical vertices
/// merged), converts units and axes. @throws InputError naming the file when it cannot be read or
/// holds no usable triangles (empty, truncated, malformed faces, NaN or infinite vertices, only
/// degenerate faces), or when the mesh after scaling is flat along an axis or larger than 10 m (wrong
/// units).
TriMesh LoadMesh(const std::filesystem::path& file, const MeshLoadOptions& options = {},
                 MeshLoadReport* report = nullptr);

/// The pipeline's mass of a mesh (kg): `mass_kg` of the mesh.json the mesh stage writes beside it, or
/// one folder up (a labels folder's labels/mesh.ply); 0 when there is none. Evaluation and label
/// validation both simulate with it, so that one dataset has one mass. @throws InputError naming a
/// mesh.json that is corrupt or whose mass_kg is not a positive number.
double PipelineMass(const std::filesystem::path& mesh);

/// Writes a binary PLY (or any assimp export format picked by the extension: .ply, .stl, .obj),
/// atomically.
void SaveMesh(const std::filesystem::path& file, const TriMesh& mesh);

}  // namespace gf
