#include "io/mesh_io.h"

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "io/cloud_io.h"
#include "io/ply_header.h"

namespace fs = std::filesystem;

namespace gf {

std::string MeshLoadOptions::Check() const { return CheckOptionRanges(*this); }

Eigen::Isometry3d UpAxisToZ(UpAxis up) {
  Eigen::Isometry3d T_obj_file = Eigen::Isometry3d::Identity();
  if (up == UpAxis::kY) T_obj_file.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return T_obj_file;
}

double PipelineMass(const fs::path& mesh) {
  for (const fs::path& j : {mesh.parent_path() / "mesh.json", mesh.parent_path().parent_path() / "mesh.json"}) {
    std::error_code ec;
    if (!fs::is_regular_file(j, ec)) continue;
    const nlohmann::json m = ReadJsonFile(j);  // a corrupt file is an InputError naming it
    if (!m.contains("mass_kg")) continue;
    if (!m["mass_kg"].is_number() || !(m["mass_kg"].get<double>() > 0) || !std::isfinite(m["mass_kg"].get<double>()))
      throw InputError(j, "mass_kg must be a positive number");
    return m["mass_kg"];
  }
  return 0;
}

namespace {

struct Collected {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  size_t faces_read = 0;
  size_t degenerate = 0;
  size_t non_finite = 0;
};

// A triangle of collected vertices, unless it has non-finite corners or no area (both counted).
void AddTriangle(const Eigen::Vector3i& tri, Collected* out) {
  ++out->faces_read;
  bool finite = true;
  for (int k = 0; k < 3; ++k) finite = finite && out->vertices[tri[k]].allFinite();
  if (!finite) {
    ++out->non_finite;
    return;
  }
  const Eigen::Vector3d e1 = out->vertices[tri[1]] - out->vertices[tri[0]];
  const Eigen::Vector3d e2 = out->vertices[tri[2]] - out->vertices[tri[0]];
  const double scale2 = std::max({e1.squaredNorm(), e2.squaredNorm(), 1e-300});
  if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || e1.cross(e2).squaredNorm() <= 1e-24 * scale2 * scale2) {
    ++out->degenerate;
    return;
  }
  out->faces.push_back(tri);
}

void CollectNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, Collected* out) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const int base = static_cast<int>(out->vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = transform * mesh->mVertices[v];
      out->vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      AddTriangle({base + int(face.mIndices[0]), base + int(face.mIndices[1]), base + int(face.mIndices[2])}, out);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) CollectNode(scene, node->mChildren[c], transform, out);
}

// Debian 12's assimp (5.2) skips a '\n' byte that follows a binary PLY's end_header even when it is
// data (assimp issue #5341, fixed upstream only in 2025) and reads every face shifted: such files
// (1 in 256 binary PLYs) are read by PCL's PLY reader instead. So are files with an element whose name
// assimp does not know: it reads such an element's count as 0 and the rest of the body from the wrong
// offset (a tetrahedron with `element extra 2` before its faces came out as 2 triangles in ASCII; in
// binary a face's list size came from the extra element's bytes, 8.6 GB; found from fuzz_mesh_ply's
// `element fa 8`, 2026-12-24, the seed unknown_element.ply).
bool AssimpMisreadsPly(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return false;
  static const std::set<std::string> kAssimpElements = {"vertex", "face", "tristrips", "edge", "material", "TextureFile"};
  bool binary = false;
  for (int lines = 0; lines < 100000 && std::getline(in, line); ++lines) {
    if (line.rfind("format", 0) == 0) binary = line.find("ascii") == std::string::npos;
    if (line.rfind("element ", 0) == 0) {
      std::istringstream words(line.substr(8));
      std::string name;
      if (words >> name && !kAssimpElements.count(name)) return true;
    }
    if (line.rfind("end_header", 0) == 0) return binary && line.back() != '\r' && in.peek() == '\n';
  }
  return false;
}

Collected CollectPlyWithPcl(const fs::path& file) {
  Eigen::MatrixX3d V;
  std::vector<std::vector<int>> polygons;
  ReadPlyPolygonsWithPcl(file, &V, &polygons);
  Collected c;
  for (Eigen::Index i = 0; i < V.rows(); ++i) c.vertices.emplace_back(V.row(i).transpose());
  for (size_t f = 0; f < polygons.size(); ++f) {
    const std::vector<int>& p = polygons[f];
    for (int k : p)
      if (k < 0 || k >= V.rows())
        throw InputError(file, "face " + std::to_string(f) + " refers to vertex " + std::to_string(k) + " of " +
                                   std::to_string(V.rows()));
    // Polygons as fans, as assimp's triangulation does for convex ones.
    for (size_t k = 2; k < p.size(); ++k) AddTriangle({p[0], p[k - 1], p[k]}, &c);
  }
  return c;
}

// What assimp's post-processing assumes of a scene and its importers do not guarantee: every face
// has indices, every index names a vertex, every node names a mesh, and each mesh's primitive types
// are those of its faces (the PLY reader declares polygons for faces it never read). Primitive types
// are recomputed in place.
void CheckImportedScene(const fs::path& file, aiScene* scene) {
  if (scene->mNumMeshes > 0 && !scene->mMeshes) throw InputError(file, "malformed mesh (no mesh data)");
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    aiMesh* mesh = scene->mMeshes[m];
    if (!mesh) throw InputError(file, "malformed mesh (mesh " + std::to_string(m) + " missing)");
    if (mesh->mNumVertices > 0 && !mesh->mVertices)
      throw InputError(file, "malformed mesh (mesh " + std::to_string(m) + " has no vertex positions)");
    if (mesh->mNumFaces > 0 && !mesh->mFaces)
      throw InputError(file, "malformed mesh (mesh " + std::to_string(m) + " has no face list)");
    unsigned types = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices == 0 || !face.mIndices)
        throw InputError(file, "face " + std::to_string(f) + " has no vertex indices (truncated file?)");
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw InputError(file, "face " + std::to_string(f) + " refers to vertex " +
                                     std::to_string(face.mIndices[k]) + " of " +
                                     std::to_string(mesh->mNumVertices));
      types |= face.mNumIndices == 1   ? aiPrimitiveType_POINT
               : face.mNumIndices == 2 ? aiPrimitiveType_LINE
               : face.mNumIndices == 3 ? aiPrimitiveType_TRIANGLE
                                       : aiPrimitiveType_POLYGON;
    }
    if (mesh->mNumFaces > 0) mesh->mPrimitiveTypes = types;
  }
  std::vector<const aiNode*> nodes{scene->mRootNode};
  while (!nodes.empty()) {
    const aiNode* node = nodes.back();
    nodes.pop_back();
    if (node->mNumMeshes > 0 && !node->mMeshes) throw InputError(file, "malformed mesh (node without meshes)");
    for (unsigned k = 0; k < node->mNumMeshes; ++k)
      if (node->mMeshes[k] >= scene->mNumMeshes)
        throw InputError(file, "malformed mesh (node refers to mesh " + std::to_string(node->mMeshes[k]) + ")");
    if (node->mNumChildren > 0 && !node->mChildren) throw InputError(file, "malformed mesh (node children)");
    for (unsigned c = 0; c < node->mNumChildren; ++c) {
      if (!node->mChildren[c]) throw InputError(file, "malformed mesh (missing node)");
      nodes.push_back(node->mChildren[c]);
    }
  }
}

// Exact positions as hash keys (the bits of the three coordinates).
struct PositionHash {
  size_t operator()(const std::array<double, 3>& p) const {
    uint64_t h = 1469598103934665603ull;
    for (double x : p) {
      uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
    }
    return static_cast<size_t>(h ^ (h >> 29));
  }
};

// Graspable objects fit in a few metres; a mesh this large is in other units (millimetres: --scale 0.001).
constexpr double kMaxMeshExtentM = 10.0;

// A mesh flat along an axis (a sheet, a single polygon) has no volume to render, grasp or simulate;
// one larger than kMaxMeshExtentM was read in the wrong units. Both are input errors, not work failures
// downstream ("no grasp found", a capture of nothing but object).
void CheckMeshSize(const fs::path& file, const TriMesh& mesh) {
  const Eigen::Vector3d size = mesh.Bounds().sizes();
  const auto mm = [](double m) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", m * 1000);
    return std::string(buf);
  };
  const std::string box = mm(size.x()) + " x " + mm(size.y()) + " x " + mm(size.z()) + " mm";
  if (!size.allFinite() || size.maxCoeff() > kMaxMeshExtentM)
    throw InputError(file, "mesh is " + box + " after scaling, larger than " + std::to_string(int(kMaxMeshExtentM)) +
                               " m: wrong units? (--scale 0.001 for millimetres)");
  if (!(size.minCoeff() > 1e-6 * size.maxCoeff()))
    throw InputError(file, "mesh is flat (" + box + "): it encloses no volume");
}

// Every triangle of the file as assimp reads it.
Collected CollectWithAssimp(const fs::path& file) {
  Assimp::Importer importer;
  // Points and lines are dropped at import; only triangles (after triangulation) remain.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Post-processing runs only after CheckImportedScene: assimp's steps assert (abort the process) on
  // what its importers let through from damaged files, e.g. a PLY cut off in its vertex list.
  const aiScene* scene = importer.ReadFile(file.string(), 0u);
  if (!scene || !scene->mRootNode) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "unknown format";
    throw InputError(file, "not a readable mesh (" + why + ")");
  }
  CheckImportedScene(file, const_cast<aiScene*>(scene));
  scene = importer.ApplyPostProcessing(aiProcess_ValidateDataStructure | aiProcess_Triangulate |
                                       aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "invalid data";
    throw InputError(file, "not a readable mesh (" + why + ")");
  }
  Collected c;
  CollectNode(scene, scene->mRootNode, aiMatrix4x4(), &c);
  return c;
}

}  // namespace

TriMesh LoadMesh(const fs::path& file, const MeshLoadOptions& options, MeshLoadReport* report) {
  if (auto why = options.Check(); !why.empty()) throw UsageError("mesh options: " + why);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "no such mesh file");
  if (fs::file_size(file, ec) == 0) throw InputError(file, "mesh file is empty");
  CheckPlyHeader(file);
  // assimp picks its PLY reader by the extension and then trusts whatever the file holds; only a file
  // that begins as a PLY gets the header check above.
  std::string extension = file.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (extension == ".ply" && !HasPlyMagic(file)) throw InputError(file, "not a PLY mesh (its first line is not 'ply')");

  const Collected c = AssimpMisreadsPly(file) ? CollectPlyWithPcl(file) : CollectWithAssimp(file);
  if (c.faces_read == 0) throw InputError(file, "holds no triangles");
  if (c.faces.empty()) {
    if (c.non_finite > 0) throw InputError(file, "every triangle has NaN or infinite vertices");
    throw InputError(file, "holds only degenerate triangles");
  }
  if (c.non_finite > 0)
    throw InputError(file, std::to_string(c.non_finite) + " triangles have NaN or infinite vertices");

  // Keep only referenced vertices, one per position, renumbered in order of first use. Assimp joins
  // only vertices equal in every attribute, so a textured mesh (YCB's google_16k: a vertex on a UV
  // seam has a texture coordinate per side) or one split by material would stay cut along its seams,
  // open where the surface is closed; welding exact positions closes it again.
  std::vector<int> remap(c.vertices.size(), -1);
  std::unordered_map<std::array<double, 3>, int, PositionHash> index_of_position;
  index_of_position.reserve(c.vertices.size());
  std::vector<int> first_vertex;
  for (const auto& f : c.faces)
    for (int k = 0; k < 3; ++k) {
      if (remap[f[k]] >= 0) continue;
      const Eigen::Vector3d& p = c.vertices[f[k]];
      // + 0.0 makes -0.0 into 0.0: equal positions, equal keys.
      const std::array<double, 3> key{p.x() + 0.0, p.y() + 0.0, p.z() + 0.0};
      const auto [it, added] = index_of_position.try_emplace(key, static_cast<int>(first_vertex.size()));
      if (added) first_vertex.push_back(f[k]);
      remap[f[k]] = it->second;
    }
  TriMesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(first_vertex.size()), 3);
  for (size_t i = 0; i < first_vertex.size(); ++i)
    mesh.V.row(static_cast<Eigen::Index>(i)) = c.vertices[first_vertex[i]].transpose() * options.scale;
  mesh.F.resize(static_cast<Eigen::Index>(c.faces.size()), 3);
  for (size_t f = 0; f < c.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(f), k) = remap[c.faces[f][k]];

  if (options.up != UpAxis::kZ) mesh.Transform(UpAxisToZ(options.up));
  if (options.recenter) {
    const Eigen::AlignedBox3d box = mesh.Bounds();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(-box.center().x(), -box.center().y(), -box.min().z());
    mesh.Transform(T);
  }
  CheckMeshSize(file, mesh);
  if (report) {
    report->faces_read = c.faces_read;
    report->degenerate_faces_removed = c.degenerate;
  }
  return mesh;
}

namespace {

// Debian 12's assimp (5.2) skips a '\n' byte that follows a binary PLY's end_header even when it is
// data (assimp issue #5341; fixed upstream only in 2025), and reads every face shifted by it: a mesh
// whose first vertex's x (a little-endian float) starts with byte 0x0a could not be read back, 1 in 256
// of the meshes written (found on a mesh the mesh stage had written; no other byte value does it). Such
// a mesh is written with another vertex first, the faces renumbered: the same surface.
// Empty when the mesh can be written as it is.
std::optional<TriMesh> WithPlyReadableFirstVertex(const TriMesh& mesh) {
  const auto starts_with_line_end = [&](Eigen::Index v) {
    const float x = static_cast<float>(mesh.V(v, 0));
    unsigned char bytes[sizeof x];
    std::memcpy(bytes, &x, sizeof x);
    return bytes[0] == '\n';  // the file is little-endian, as this machine
  };
  if (mesh.V.rows() == 0 || !starts_with_line_end(0)) return std::nullopt;
  Eigen::Index other = 1;
  while (other < mesh.V.rows() && starts_with_line_end(other)) ++other;
  if (other == mesh.V.rows()) return std::nullopt;
  TriMesh swapped = mesh;
  swapped.V.row(0).swap(swapped.V.row(other));
  for (Eigen::Index f = 0; f < swapped.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int& i = swapped.F(f, k);
      i = i == 0 ? static_cast<int>(other) : i == other ? 0 : i;
    }
  return swapped;
}

}  // namespace

void SaveMesh(const fs::path& file, const TriMesh& mesh_in) {
  std::string ext = file.extension().string();
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(ch));
  std::string format;
  if (ext == ".ply") format = "plyb";
  else if (ext == ".stl") format = "stlb";
  else if (ext == ".obj") format = "objnomtl";
  else throw UsageError(file.string() + ": unsupported mesh output format (use .ply, .stl or .obj)");
  // Copied only in the rare case that needs it: a mesh can be millions of triangles.
  const std::optional<TriMesh> reordered = format == "plyb" ? WithPlyReadableFirstVertex(mesh_in) : std::nullopt;
  const TriMesh& mesh = reordered ? *reordered : mesh_in;

  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene.mNumMeshes = 1;
  auto* m = new aiMesh();
  scene.mMeshes = new aiMesh*[1]{m};
  scene.mRootNode->mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned>(mesh.V.rows());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned i = 0; i < m->mNumVertices; ++i)
    m->mVertices[i] = aiVector3D(static_cast<ai_real>(mesh.V(i, 0)), static_cast<ai_real>(mesh.V(i, 1)),
                                 static_cast<ai_real>(mesh.V(i, 2)));
  m->mNumFaces = static_cast<unsigned>(mesh.F.rows());
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3]{static_cast<unsigned>(mesh.F(f, 0)),
                                            static_cast<unsigned>(mesh.F(f, 1)),
                                            static_cast<unsigned>(mesh.F(f, 2))};
  }
  WriteAtomic(file, [&](const fs::path& tmp) {
    Assimp::Exporter exporter;
    if (exporter.Export(&scene, format, tmp.string()) != AI_SUCCESS)
      throw Error(file.string() + ": cannot write mesh: " + exporter.GetErrorString());
  });
}

}  // namespace gf
