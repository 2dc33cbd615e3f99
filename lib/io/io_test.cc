#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <algorithm>
#include <array>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/error.h"
#include "core/transform.h"
#include "core/json_io.h"
#include "io/capture.h"
#include "io/cloud_io.h"
#include "io/grasp_file.h"
#include "io/manifest.h"
#include "io/mesh_io.h"
#include "io/png_reader.h"
#include "io/png_writer.h"
#include "io/sim_file.h"
#include "io/symmetries.h"
#include "testing/grasp_files.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;
using namespace gf;

namespace {

using gf::testing::TempDir;

void WriteText(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// A 10 x 20 x 30 cm box, y-up, in centimetres, as a triangle soup (every triangle its own vertices),
// lying on y = 0.
std::string CubeSoupObjCmYUp() {
  const double sx = 10, sy = 30, sz = 20;  // y is up: height 30
  std::vector<Eigen::Vector3d> c;
  for (int i = 0; i < 8; ++i)
    c.emplace_back((i & 1 ? 0.5 : -0.5) * sx, (i & 2 ? 1.0 : 0.0) * sy, (i & 4 ? 0.5 : -0.5) * sz);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::ostringstream s;
  int n = 0;
  for (auto& q : quads) {
    for (int t = 0; t < 2; ++t) {
      const int idx[3] = {q[0], q[1 + t], q[2 + t]};
      for (int k : idx) s << "v " << c[k].x() << " " << c[k].y() << " " << c[k].z() << "\n";
      s << "f " << n + 1 << " " << n + 2 << " " << n + 3 << "\n";
      n += 3;
    }
  }
  return s.str();
}

}  // namespace

TEST(MeshIo, TriangleSoupInCentimetresYUp) {
  const fs::path dir = TempDir("soup");
  WriteText(dir / "box.obj", CubeSoupObjCmYUp());
  MeshLoadOptions o;
  o.scale = 0.01;
  o.up = UpAxis::kY;
  const TriMesh m = LoadMesh(dir / "box.obj", o);
  EXPECT_EQ(m.num_faces(), 12);
  EXPECT_EQ(m.num_vertices(), 8);  // soup vertices merged
  const Eigen::AlignedBox3d b = m.Bounds();
  EXPECT_NEAR(b.sizes().x(), 0.10, 1e-6);
  EXPECT_NEAR(b.sizes().y(), 0.20, 1e-6);
  EXPECT_NEAR(b.sizes().z(), 0.30, 1e-6);  // y-up height became z
  EXPECT_NEAR(b.min().z(), 0.0, 1e-6);
  EXPECT_NEAR(std::abs(m.SignedVolume()), 0.1 * 0.2 * 0.3, 1e-7);

  SaveMesh(dir / "out.ply", m);
  const TriMesh back = LoadMesh(dir / "out.ply");
  EXPECT_EQ(back.num_faces(), 12);
  EXPECT_NEAR(back.SignedVolume(), m.SignedVolume(), 1e-7);
}

// YCB's scanned meshes as they are downloaded: google_16k/textured.obj (metres, z up, with
// `mtllib textured.mtl`, vt/vn and v/vt/vn faces, its texture_map.png possibly absent) and
// berkeley_processed's poisson/textured.ply (metres, per-face texcoord lists, vertex colours). Both
// load with the defaults: no unit or axis flags, the geometry exactly as written.
TEST(MeshIo, YcbGoogle16kObjAndPoissonPlyLoadInMetres) {
  const fs::path dir = TempDir("ycb_meshes");
  // A sugar-box-sized box (38 x 89 x 175 mm) off the origin, as YCB's meshes are (not in the turntable frame).
  const Eigen::Vector3d size(0.038, 0.089, 0.175), centre(0.012, -0.007, 0.031);
  std::vector<Eigen::Vector3d> c;
  for (int i = 0; i < 8; ++i)
    c.push_back(centre + Eigen::Vector3d((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                                         (i & 4 ? 0.5 : -0.5) * size.z()));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  fs::create_directories(dir / "google_16k");
  fs::create_directories(dir / "poisson");
  std::ostringstream obj, ply_faces;
  obj << "# YCB-style\nmtllib textured.mtl\n";
  for (const auto& v : c) obj << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (int k = 0; k < 4; ++k) obj << "vt " << (k & 1) << " " << (k >> 1) << "\n";
  for (int k = 0; k < 6; ++k) obj << "vn 0 0 1\n";
  obj << "usemtl material_0\n";
  for (int q = 0; q < 6; ++q)
    for (int t = 0; t < 2; ++t) {
      const int idx[3] = {quads[q][0], quads[q][1 + t], quads[q][2 + t]};
      obj << "f";
      for (int j = 0; j < 3; ++j) obj << " " << idx[j] + 1 << "/" << j + 1 << "/" << q + 1;
      obj << "\n";
      ply_faces << "3 " << idx[0] << " " << idx[1] << " " << idx[2] << " 6 0 0 1 0 1 1\n";
    }
  WriteText(dir / "google_16k/textured.obj", obj.str());
  WriteText(dir / "google_16k/textured.mtl", "newmtl material_0\nKd 1 1 1\nmap_Kd texture_map.png\n");
  std::ostringstream ply;
  ply << "ply\nformat ascii 1.0\ncomment PCL generated\nelement vertex 8\nproperty float x\nproperty float y\n"
         "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 12\n"
         "property list uchar int vertex_indices\nproperty list uchar float texcoord\nend_header\n";
  for (const auto& v : c) ply << v.x() << " " << v.y() << " " << v.z() << " 200 180 40\n";
  ply << ply_faces.str();
  WriteText(dir / "poisson/textured.ply", ply.str());

  for (const fs::path& file : {dir / "google_16k/textured.obj", dir / "poisson/textured.ply"}) {
    const TriMesh m = LoadMesh(file);
    EXPECT_EQ(m.num_faces(), 12) << file;
    EXPECT_EQ(m.num_vertices(), 8) << file;  // the OBJ's per-corner vt/vn do not split its vertices
    const Eigen::AlignedBox3d b = m.Bounds();
    EXPECT_LT((b.sizes() - size).norm(), 1e-6) << file << ": " << b.sizes().transpose();
    EXPECT_LT((b.center() - centre).norm(), 1e-6) << file << ": " << b.center().transpose();
    EXPECT_NEAR(std::abs(m.SignedVolume()), size.prod(), 1e-9) << file;
  }
}

// A binary PLY whose data starts with a line-end byte (the first vertex's x = 0.01f is 0x3c23d70a,
// little-endian 0a d7 23 3c): Debian's assimp skipped that byte and read every face shifted ("face 0
// refers to vertex 16777216"), found on a mesh the mesh stage had written. SaveMesh writes another
// vertex first, and the mesh reads back as the same surface; such a file from another tool is read
// by PCL's PLY reader instead.
TEST(MeshIo, BinaryPlyWhoseDataStartsWithALineEndByteLoads) {
  const fs::path dir = TempDir("ply_line_end");
  for (const double x0 : {0.01, 0.0100000007, 0.25}) {
    TriMesh tet;
    tet.V.resize(4, 3);
    tet.V << x0, 0, 0, x0 + 0.1, 0, 0, x0, 0.1, 0, x0, 0, 0.1;
    tet.F.resize(4, 3);
    tet.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
    SaveMesh(dir / "tet.ply", tet);
    const TriMesh back = LoadMesh(dir / "tet.ply");
    ASSERT_EQ(back.num_faces(), 4) << x0;
    ASSERT_EQ(back.num_vertices(), 4) << x0;
    // The same surface (vertex order may differ): the same corners, the same oriented volume.
    EXPECT_TRUE(back.Bounds().min().isApprox(tet.Bounds().min(), 1e-6)) << x0;
    EXPECT_TRUE(back.Bounds().max().isApprox(tet.Bounds().max(), 1e-6)) << x0;
    EXPECT_NEAR(back.SignedVolume(), tet.SignedVolume(), 1e-9) << x0;
    EXPECT_GT(back.SignedVolume(), 0) << x0;
  }
  // Another tool's file of that kind (vertex 0 first, a colour per vertex, a quad): read all the same.
  const float V[5][3] = {{0.01f, 0, 0}, {0.11f, 0, 0}, {0.01f, 0.1f, 0}, {0.11f, 0.1f, 0}, {0.06f, 0.05f, 0.1f}};
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                    "property float z\nproperty uchar red\nelement face 5\nproperty list uchar int vertex_indices\n"
                    "end_header\n";
  for (const auto& v : V) {
    ply.append(reinterpret_cast<const char*>(v), sizeof v);
    ply.push_back(static_cast<char>(200));
  }
  const std::vector<std::vector<int>> faces = {{0, 2, 3, 1}, {0, 1, 4}, {1, 3, 4}, {3, 2, 4}, {2, 0, 4}};
  for (const auto& f : faces) {
    ply.push_back(static_cast<char>(f.size()));
    for (int k : f) ply.append(reinterpret_cast<const char*>(&k), sizeof k);
  }
  ASSERT_EQ(ply[ply.find("end_header\n") + 11], '\n');
  WriteText(dir / "pyramid.ply", ply);
  const TriMesh pyramid = LoadMesh(dir / "pyramid.ply");
  EXPECT_EQ(pyramid.num_faces(), 6);
  EXPECT_EQ(pyramid.num_vertices(), 5);
  EXPECT_NEAR(pyramid.SignedVolume(), 0.1 * 0.1 * 0.1 / 3, 1e-9);
}

// An element whose name assimp does not know (here `extra`, before the faces): Debian's assimp read its
// count as 0 and the rest of the body from the wrong place. The ASCII tetrahedron came out as 2 triangles
// (silently), the binary one took a face's list size from the extra element's bytes (the seed
// unknown_element.ply: 8.6 GB). Such files are read by PCL's PLY reader, in both encodings.
TEST(MeshIo, AnElementAssimpDoesNotKnowIsReadAsDeclared) {
  const fs::path dir = TempDir("ply_unknown_element");
  const std::string header = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                             "element extra 2\nproperty float w\nelement face 4\n"
                             "property list uint int vertex_indices\nend_header\n";
  WriteText(dir / "ascii.ply", "ply\nformat ascii 1.0\n" + header +
                                   "0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n5\n6\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  std::string binary = "ply\nformat binary_little_endian 1.0\n" + header;
  const auto append = [&binary](auto value) { binary.append(reinterpret_cast<const char*>(&value), sizeof value); };
  const float vertices[4][3] = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};
  for (const auto& v : vertices)
    for (const float x : v) append(x);
  for (int i = 0; i < 2; ++i) append(uint32_t{1} << 24);  // the extra element: as a list size, 16M
  for (const auto& face : {std::array<int32_t, 3>{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}) {
    append(uint32_t{3});
    for (const int32_t index : face) append(index);
  }
  WriteText(dir / "binary.ply", binary);
  for (const char* name : {"ascii.ply", "binary.ply"}) {
    const TriMesh tet = LoadMesh(dir / name);
    EXPECT_EQ(tet.num_faces(), 4) << name;
    EXPECT_EQ(tet.num_vertices(), 4) << name;
    EXPECT_NEAR(tet.SignedVolume(), 0.1 * 0.1 * 0.1 / 6, 1e-9) << name;
  }
}

TEST(MeshIo, BadMeshesAreInputErrorsNamingTheFile) {
  const fs::path dir = TempDir("bad");
  WriteText(dir / "empty.obj", "");
  WriteText(dir / "text.stl", "this is not a mesh at all, just words\n");
  WriteText(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(dir / "inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(dir / "degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n");
  WriteText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\n");
  WriteText(dir / "truncated.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
            "property float y\nproperty float z\nelement face 50\nproperty list uchar int vertex_indices\n"
            "end_header\n\x01\x02\x03");
  for (const char* name : {"empty.obj", "text.stl", "nan.obj", "inf.obj", "degenerate.obj", "points.obj",
                           "truncated.ply", "missing.obj"}) {
    try {
      LoadMesh(dir / name);
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& e) {
      EXPECT_EQ(e.exit_code(), 3);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

// Issue 16: the first 300 bytes of a valid ASCII PLY aborted the process inside assimp's
// triangulation (its reader declares polygons for faces it never read). Every prefix of a valid mesh
// file, in each format, must load or be an InputError naming the file.
TEST(MeshIo, EveryPrefixOfAValidMeshLoadsOrIsAnInputError) {
  const fs::path dir = TempDir("prefix");
  std::ostringstream ply;
  ply << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) ply << (i & 4 ? 0.05 : 0.0) << " " << (i & 2 ? 0.05 : 0.0) << " " << (i & 1 ? 0.05 : 0.0) << "\n";
  for (const char* q : {"0 2 3 1", "4 5 7 6", "0 1 5 4", "2 6 7 3", "0 4 6 2", "1 3 7 5"}) ply << "4 " << q << "\n";
  WriteText(dir / "box_ascii.ply", ply.str());
  EXPECT_EQ(LoadMesh(dir / "box_ascii.ply").num_faces(), 12);
  WriteText(dir / "box.obj", CubeSoupObjCmYUp());
  MeshLoadOptions cm;
  cm.scale = 0.01;
  SaveMesh(dir / "box_binary.ply", LoadMesh(dir / "box.obj", cm));
  SaveMesh(dir / "box_binary.stl", LoadMesh(dir / "box.obj", cm));
  for (const char* name : {"box_ascii.ply", "box.obj", "box_binary.ply", "box_binary.stl"}) {
    std::ifstream in(dir / name, std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(whole.size(), 100u) << name;
    for (size_t n = 1; n < whole.size(); ++n) {
      const fs::path cut = dir / ("cut_" + std::to_string(n) + "_" + name);
      WriteText(cut, whole.substr(0, n));
      try {
        LoadMesh(cut);
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(cut.filename().string()), std::string::npos) << e.what();
      }
      fs::remove(cut);
    }
  }
}

// Both PLY readers, the cloud's (PCL) and the mesh's (assimp), refuse `file` with an InputError naming it
// and saying `reason`.
namespace {
void ExpectBothReadersRefuse(const fs::path& file, const std::string& reason) {
  for (int reader = 0; reader < 2; ++reader) {
    try {
      if (reader == 0) ReadCloud(file);
      else LoadMesh(file);
      ADD_FAILURE() << file << " loaded by the " << (reader == 0 ? "cloud" : "mesh") << " reader";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  }
}
}  // namespace

// Found by fuzz/ (cloud, mesh_ply): a PLY header declaring 4e9 points made PCL allocate 96 GB (out of
// memory), one cut before end_header made assimp's reader loop forever (the prefixes above).
TEST(PlyHeader, DeclaredCountsBeyondTheFileAreInputErrors) {
  const fs::path dir = TempDir("plyheader");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                           "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  WriteText(dir / "cloud.ply", head + "0 0 0 0 0 1\n");
  WriteText(dir / "mesh.ply", head + "element face 1\nproperty list uchar int vertex_indices\n0 0 0 0 0 1\n3 0 0 0\n");
  WriteText(dir / "header_cut.ply", head.substr(0, head.size() - 5));
  for (const char* name : {"cloud.ply", "mesh.ply", "header_cut.ply"}) ExpectBothReadersRefuse(dir / name, "PLY header");
}

// A count beyond uint64_t's range (found by fuzz_cloud: 1.9e56 vertices) is named as declared; printing
// it went through a cast that was undefined behaviour (UBSan's float-cast-overflow) and gave a wrong size.
TEST(PlyHeader, AHugeDeclaredCountIsNamedAsDeclared) {
  const fs::path dir = TempDir("plyhuge");
  WriteText(dir / "cloud.ply", "ply\nformat ascii 1.0\nelement vertex 1" + std::string(56, '8') +
                                   "\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n");
  try {
    ReadCloud(dir / "cloud.ply");
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 1.13e+57 bytes, but 6 bytes follow"), std::string::npos)
        << e.what();
  }
}

// An element declared twice: assimp sizes the array by the first declaration and writes the second's
// entries past it (a heap overflow inside libassimp, found by fuzz_mesh_ply; valgrind shows the invalid
// writes, and the sanitizers cannot, assimp being uninstrumented). Both readers refuse it, naming it.
TEST(PlyHeader, AnElementDeclaredTwiceIsAnInputError) {
  const fs::path dir = TempDir("plydup");
  const std::string vertex = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  WriteText(dir / "faces.ply", "ply\nformat ascii 1.0\n" + vertex + face + face + "end_header\n" + body);
  WriteText(dir / "vertices.ply", "ply\nformat ascii 1.0\n" + vertex + face + vertex + "end_header\n" + body);
  for (const char* name : {"faces.ply", "vertices.ply"}) ExpectBothReadersRefuse(dir / name, "declares element");
}

// A list property on the vertex element: PCL's PLY reader aborted the process on its assertion in
// vertexListPropertyContentCallback (a 530-byte input fuzz_mesh_ply found in a 20-minute run, now the
// seed vertex_list.ply).
TEST(PlyHeader, AListPropertyOnTheVertexElementIsAnInputError) {
  const fs::path dir = TempDir("plyvertexlist");
  const std::string vertex = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string list = "property list uchar int vertex_indices\n";
  WriteText(dir / "ascii.ply", "ply\nformat ascii 1.0\n" + vertex + list + "end_header\n0 0 0 1 0\n1 0 0 1 1\n0 1 0 1 2\n");
  std::string binary = "ply\nformat binary_little_endian 1.0\n" + vertex + list + "end_header\n";
  for (int i = 0; i < 3; ++i) {
    binary += std::string(12, '\0');  // x, y, z
    binary += std::string(1, '\1') + std::string(4, '\0');  // a list of one int
  }
  WriteText(dir / "binary.ply", binary);
  for (const char* name : {"ascii.ply", "binary.ply"}) ExpectBothReadersRefuse(dir / name, "list property on element 'vertex'");
}

// A header line that is no PLY keyword: with garbled ones ("elem\x85nt vertex 8", "proper") assimp took a
// 29-digit body number for a list's size and allocated 21 GB (`graspforge render` took 68 s and 20.5 GB
// before exit 3; fuzz_mesh_ply in CI's run, now the seed garbled_keywords.ply). A property before any
// element is refused too.
TEST(PlyHeader, ALineThatIsNoPlyKeywordIsAnInputError) {
  const fs::path dir = TempDir("plykeyword");
  const std::string body = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
                           "0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  WriteText(dir / "good.ply", "ply\nformat ascii 1.0\ncomment made by hand\nobj_info test\n" + body);
  EXPECT_EQ(LoadMesh(dir / "good.ply").num_faces(), 4);
  WriteText(dir / "garbled.ply", "ply\nformat ascii 1.0\nelem\x85nt vertex 8\n" + body);
  WriteText(dir / "cut.ply", "ply\nformat ascii 1.0\nproper\n" + body);
  WriteText(dir / "orphan.ply", "ply\nformat ascii 1.0\nproperty float x\n" + body);
  ExpectBothReadersRefuse(dir / "garbled.ply", "line 3 is not a PLY header line: 'elem\\x85nt vertex 8'");
  ExpectBothReadersRefuse(dir / "cut.ply", "line 3 is not a PLY header line: 'proper'");
  ExpectBothReadersRefuse(dir / "orphan.ply", "line 3 declares a property before any element");
  // A keyword ends at a space, a tab or the line's end: assimp did not take `end_header\x0b` for the
  // header's end and looped for ever (the seed end_header_vertical_tab.ply); nor an indented one.
  std::string tab = "ply\nformat ascii 1.0\n" + body;
  tab.replace(tab.find("end_header"), 10, "end_header\x0b");
  WriteText(dir / "vertical_tab.ply", tab);
  ExpectBothReadersRefuse(dir / "vertical_tab.ply", "line 9 is not a PLY header line: 'end_header\\x0b'");
  std::string indent = "ply\nformat ascii 1.0\n" + body;
  indent.replace(indent.find("element face"), 7, " element");
  WriteText(dir / "indented.ply", indent);
  ExpectBothReadersRefuse(dir / "indented.ply", "line 7 is not a PLY header line: ' element face 4'");
  // assimp read the digits beginning `111...1vertex` as the element's count (80 GB; the seed
  // element_name_digits.ply).
  std::string digits = "ply\nformat ascii 1.0\n" + body;
  digits.replace(digits.find("element vertex"), 14, "element 111111111111111111111vertex");
  WriteText(dir / "digits.ply", digits);
  ExpectBothReadersRefuse(dir / "digits.ply", "element name '111111111111111111111ver' does not begin with a letter");
}

// An ASCII face's list size is what assimp allocates by: a 14-digit one on a clean header took 18 GB
// (fuzz_mesh_ply, now the seed long_list_size.ply). A size its count type cannot hold, one the bytes
// left cannot hold, or one that is not a whole number is refused.
TEST(PlyHeader, AnAsciiListSizeBeyondItsTypeOrTheFileIsAnInputError) {
  const fs::path dir = TempDir("plylistsize");
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
                             "0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n";
  WriteText(dir / "good.ply", header + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  EXPECT_EQ(LoadMesh(dir / "good.ply").num_faces(), 4);
  WriteText(dir / "uchar.ply", header + "3 0 2 1\n300 0 1 3\n3 0 3 2\n3 1 2 3\n");
  WriteText(dir / "long.ply", header + "3 0 2 1\n49999999999999 0 1 3\n3 0 3 2\n3 1 2 3\n");
  WriteText(dir / "fraction.ply", header + "3 0 2 1\n2.5 0 1 3\n3 0 3 2\n3 1 2 3\n");
  ExpectBothReadersRefuse(dir / "uchar.ply", "list size of '300' (a uchar");
  ExpectBothReadersRefuse(dir / "long.ply", "list size of '49999999999999'");
  ExpectBothReadersRefuse(dir / "fraction.ply", "list size of '2.5'");
  // An int count may be large, but not larger than what follows it.
  std::string big = header;
  big.replace(big.find("list uchar"), 10, "list int");
  WriteText(dir / "int.ply", big + "3 0 2 1\n200 0 1 3\n3 0 3 2\n3 1 2 3\n");
  ExpectBothReadersRefuse(dir / "int.ply", "list size of '200' (a int, 3 values left on its line)");
  // A blank line among the entries: assimp skips it, so it and the walk disagreed on which lines are
  // faces, and a long vertex value became a list size (the seed blank_body_line.ply).
  std::string blank = header + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  blank.insert(blank.find("0.1 0 0\n"), "\n");
  WriteText(dir / "blank.ply", blank);
  ExpectBothReadersRefuse(dir / "blank.ply", "blank line where element 'vertex' entry 1 should be");
  // A body that ends early: assimp parsed its last line again as every entry left, and took a long
  // vertex value for a face's list size (2.8 GB; the seed body_ends_early.ply).
  WriteText(dir / "short.ply", header + "3 0 2 1\n");
  ExpectBothReadersRefuse(dir / "short.ply", "body ends where element 'face' entry 1 should be (truncated file?)");
}

// A binary face's list size is what assimp resizes the list by before it reads the items: a uint size
// of 2^29 in a 230-byte file took 25 s and 4.2 GB, 2^32 - 16 needs 34 GB (the seed binary_list_size.ply).
// A size beyond the bytes left is refused, in either byte order, and a signed size below zero.
TEST(PlyHeader, ABinaryListSizeBeyondTheFileIsAnInputError) {
  const fs::path dir = TempDir("plybinlist");
  const auto write = [&](const std::string& name, const std::string& order, const std::string& count_type,
                         const std::string& size_bytes) {
    std::string ply = "ply\nformat " + order + " 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 4\nproperty list " + count_type + " int vertex_indices\nend_header\n";
    const auto append = [&ply](auto value) { ply.append(reinterpret_cast<const char*>(&value), sizeof value); };
    const float vertices[4][3] = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};  // this host's order
    for (const auto& v : vertices)
      for (const float x : v) append(x);
    for (const auto& face : {std::array<int32_t, 3>{0, 2, 1}, {0, 1, 3}, {0, 3, 2}}) {  // a tetrahedron
      ply += order == "binary_big_endian" ? std::string("\0\0\0\x03", 4) : std::string("\x03\0\0\0", 4);
      for (const int32_t index : face) append(index);
    }
    ply += size_bytes;  // the last face's: what the cases below vary
    for (const int32_t index : {1, 2, 3}) append(index);
    WriteText(dir / name, ply);
  };
  write("good.ply", "binary_little_endian", "uint", std::string("\x03\0\0\0", 4));
  EXPECT_EQ(LoadMesh(dir / "good.ply").num_faces(), 4);
  write("huge.ply", "binary_little_endian", "uint", "\xf0\xff\xff\xff");
  write("big_endian.ply", "binary_big_endian", "uint", std::string("\x20\0\0\0", 4));
  write("four.ply", "binary_little_endian", "uint", std::string("\x04\0\0\0", 4));
  write("negative.ply", "binary_little_endian", "int", "\xff\xff\xff\xff");
  ExpectBothReadersRefuse(dir / "huge.ply", "list size of 4294967280 (a uint, element 'face' entry 3), but 12 bytes follow");
  ExpectBothReadersRefuse(dir / "big_endian.ply", "list size of 536870912 (a uint");
  ExpectBothReadersRefuse(dir / "four.ply", "list size of 4 (a uint");
  ExpectBothReadersRefuse(dir / "negative.ply", "list size of 1 below zero (a int");
  // A body that ends inside its last face is refused as in ASCII.
  fs::copy_file(dir / "good.ply", dir / "cut.ply");
  fs::resize_file(dir / "cut.ply", fs::file_size(dir / "good.ply") - 14);  // inside its list size
  ExpectBothReadersRefuse(dir / "cut.ply", "binary PLY body ends inside element 'face' entry 3 (truncated file?)");
}

// The header's words are the format's: a format, property type or list count type it does not define
// is refused (assimp reads any other format word as binary, and sizes values by their types).
TEST(PlyHeader, AFormatOrTypeTheFormatDoesNotDefineIsAnInputError) {
  const fs::path dir = TempDir("plytypes");
  const std::string vertex = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string rest = "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const std::string good = "ply\nformat ascii 1.0\n" + vertex + rest;
  // Each case: the good file with one piece of its header replaced, and what the readers must say.
  // The garbled property line is the seed garbled_property_name.ply's kind: assimp read it otherwise
  // than this check and allocated 12.9 GB by the first body bytes.
  struct Case {
    const char* name;
    std::string from, to, reason;
  };
  const Case cases[] = {
      {"format.ply", "format ascii", "format binary_middle_endian", "unknown format 'binary_middle_endian'"},
      {"type.ply", "float y", "flaot y", "line 5: unknown property type 'flaot'"},
      {"count.ply", "list uchar", "list float", "a list's count type must be a whole-number type, not 'float'"},
      {"element.ply", "vertex 3", "vertex 3x", "bad element line 'element vertex 3x'"},
      {"unnamed.ply", "float z", "float", "line 6 has 2 words, not 3: 'property float'"},
      {"no_format.ply", "format ascii 1.0\n", "", "an element before its format line"},
      {"garbled.ply", "float y", "float \x82\xf5operty float y", "line 5 holds a byte that is not printable ASCII"},
      {"words.ply", "float y", "float y z", "line 5 has 4 words, not 3: 'property float y z'"},
      // assimp took `element \tvertex 3` for an element of no entries (the seed element_tab.ply).
      {"tab.ply", "element vertex", "element \tvertex", "line 3: its words must be separated by single spaces"},
      {"spaces.ply", "float x", "float  x", "line 4: its words must be separated by single spaces"},
      // assimp read the properties after a comment as another element's (the seed
      // comment_among_properties.ply: 8 GB).
      {"comment.ply", "property float y", "comment extra 2\nproperty float y", "line 6: a property after a comment line"},
  };
  for (const auto& c : cases) {
    std::string text = good;
    text.replace(text.find(c.from), c.from.size(), c.to);
    WriteText(dir / c.name, text);
    ExpectBothReadersRefuse(dir / c.name, c.reason);
  }
  WriteText(dir / "two_formats.ply", "ply\nformat ascii 1.0\nformat binary_little_endian 1.0\n" + vertex + rest);
  ExpectBothReadersRefuse(dir / "two_formats.ply", "line 3: a second format line, or one after an element");
}

// The magic in another case or after blank lines: assimp takes "Ply" for "ply", then looped for ever on
// a header without end_header (235- and 335-byte inputs fuzz_mesh_ply found, now the seeds
// magic_case.ply and magic_after_blank_line.ply).
TEST(PlyHeader, TheMagicInAnotherCaseIsAnInputError) {
  const fs::path dir = TempDir("plycase");
  const std::string rest = "format ascii 1.0\nelement vertex 3\nproperty float x\nproeprty float zer\n0 0 0\n1 0 0\n";
  WriteText(dir / "upper.ply", "PLY\n" + rest);
  WriteText(dir / "title.ply", "Ply\n" + rest);
  for (const char* name : {"upper.ply", "title.ply"}) ExpectBothReadersRefuse(dir / name, "not 'ply'");
  // After a blank line assimp takes it too, and looped as long (the seed magic_after_blank_line.ply).
  WriteText(dir / "blank.ply", "\nply\n" + rest);
  WriteText(dir / "spaces.ply", " \r\n\tPLY\n" + rest);
  ExpectBothReadersRefuse(dir / "blank.ply", "its magic 'ply' follows 1 blank or NUL bytes");
  ExpectBothReadersRefuse(dir / "spaces.ply", "its magic 'ply' follows 4 blank or NUL bytes");
  // After NUL bytes likewise (the seed magic_after_nul_bytes.ply); and a mesh file named .ply must
  // begin as one, whatever else it holds (assimp picks its PLY reader by the name).
  WriteText(dir / "nul.ply", std::string(8, '\0') + "ply\n" + rest);
  ExpectBothReadersRefuse(dir / "nul.ply", "its magic 'ply' follows 8 blank or NUL bytes");
  WriteText(dir / "other.ply", "solid x\n" + rest);
  try {
    LoadMesh(dir / "other.ply");
    ADD_FAILURE() << "other.ply loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a PLY mesh (its first line is not 'ply')"), std::string::npos) << e.what();
  }
}

// A NUL byte in an ASCII PLY: assimp then took a long number for a face's list count and allocated by
// it (16.9 GB for the 323-byte input fuzz_mesh_ply found, now the seed nul_before_long_number.ply).
TEST(PlyHeader, AnAsciiPlyWithANulByteIsAnInputError) {
  const fs::path dir = TempDir("plynul");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  WriteText(dir / "nul.ply", head + "0 0 0\n1 0 0\n0 1 0" + std::string(1, '\0') + "\n3 0 1 2\n");
  ExpectBothReadersRefuse(dir / "nul.ply", "NUL byte at offset " + std::to_string(head.size() + 17));
  // Nor another control byte or one past ASCII in the body: assimp splits values at spaces and tabs
  // only, and the list-size walk must read the values it reads. A header comment may hold UTF-8.
  WriteText(dir / "vtab.ply", head + "0 0 0\n1 0 0\n0 1 0\n3\x0b" "0 1 2\n");
  ExpectBothReadersRefuse(dir / "vtab.ply", "body holds the byte 0x0b at offset " + std::to_string(head.size() + 19));
  WriteText(dir / "utf8.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 \xc2\xb2\n");
  ExpectBothReadersRefuse(dir / "utf8.ply", "body holds the byte 0xc2");
  WriteText(dir / "comment.ply", "ply\nformat ascii 1.0\ncomment scanned by J\xc3\xbcrgen\nelement vertex 4\n"
                                 "property float x\nproperty float y\nproperty float z\nelement face 4\n"
                                 "property list uchar int vertex_indices\nend_header\n0 0 0\n0.1 0 0\n0 0.1 0\n"
                                 "0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  EXPECT_EQ(LoadMesh(dir / "comment.ply").num_faces(), 4);
}

// A cloud that is not a PLY is refused before PCL reads it: on an empty file PCL's parser branched on an
// uninitialised value (valgrind, fuzz_seeds_valgrind.cloud), and garbage was "unreadable".
TEST(PlyHeader, ACloudFileThatIsNotAPlyIsNamedSo) {
  const fs::path dir = TempDir("plymagic");
  WriteText(dir / "empty.ply", "");
  WriteText(dir / "garbage.ply", "solid cube\nfacet normal 0 0 1\n");
  for (const auto& [name, reason] : {std::pair{"empty.ply", "empty point cloud file"},
                                     std::pair{"garbage.ply", "first line is not 'ply'"}}) {
    try {
      ReadCloud(dir / name);
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  }
}

// The check must not refuse what it guards: a binary cloud exactly as long as its header declares (as
// PCL writes cloud.ply: 7 floats a point) reads back, and one byte less is refused. (The first version
// counted a byte per point on top of its properties and refused every cloud.ply fuse wrote.)
TEST(PlyHeader, ABinaryCloudOfExactlyTheDeclaredSizeLoads) {
  const fs::path dir = TempDir("plyheader_exact");
  OrientedCloud cloud;
  cloud.points = Eigen::MatrixX3d::Random(500, 3);
  cloud.normals = Eigen::MatrixX3d::Zero(500, 3);
  cloud.normals.col(2).setOnes();
  WriteCloud(dir / "cloud.ply", cloud);
  EXPECT_EQ(ReadCloud(dir / "cloud.ply").size(), 500);
  const auto size = fs::file_size(dir / "cloud.ply");
  fs::copy_file(dir / "cloud.ply", dir / "short.ply");
  fs::resize_file(dir / "short.ply", size - 1);
  EXPECT_THROW(ReadCloud(dir / "short.ply"), InputError);
}

// A capture in `dir` with one camera, cam0, 0.5 m off the turntable axis and looking at it; no frames.
Capture OneCameraCapture(const fs::path& dir) {
  Capture c;
  c.dir = dir;
  CaptureCamera cam;
  cam.id = "cam0";
  cam.T_table_cam = LookAt({0.5, 0, 0.3}, {0, 0, 0.05}, Eigen::Vector3d::UnitZ());
  c.cameras.push_back(cam);
  return c;
}

// ReadCapture(dir) refuses with an InputError whose message names capture.json and holds `reason`.
void ExpectCaptureRefused(const fs::path& dir, const std::string& reason) {
  try {
    ReadCapture(dir);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("capture.json"), std::string::npos) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << what;
  }
}

TEST(Capture, RoundTripAndPoseComposition) {
  const fs::path dir = TempDir("capture");
  Capture c = OneCameraCapture(dir);
  const CaptureCamera& cam = c.cameras[0];
  c.frames.push_back({"cam0", 90.0, "rgb/cam0_000.png", "depth/cam0_000.png", ""});
  c.extra["rig"] = "test";
  WriteCapture(c);
  const Capture back = ReadCapture(dir);
  ASSERT_EQ(back.frames.size(), 1u);
  EXPECT_EQ(back.extra["rig"], "test");
  const Eigen::Isometry3d T_cam_obj = back.T_cam_obj(back.frames[0]);
  // An object point on +x at angle 0 is on +y after the table turns 90 degrees.
  const Eigen::Vector3d p_table = cam.T_table_cam * (T_cam_obj * Eigen::Vector3d(0.1, 0, 0));
  EXPECT_TRUE(p_table.isApprox(Eigen::Vector3d(0, 0.1, 0), 1e-9));
}

TEST(Capture, RejectsNonRigidPoseAndUnknownCamera) {
  const fs::path dir = TempDir("capture_bad");
  Capture c;
  c.dir = dir;
  c.cameras.push_back({"cam0", {}, Eigen::Isometry3d::Identity()});
  c.frames.push_back({"cam0", 0.0, "", "depth/x.png", ""});
  nlohmann::json j = CaptureToJson(c);
  j["cameras"][0]["T_table_cam"][0][0] = 1.5;
  WriteText(dir / "capture.json", j.dump());
  EXPECT_THROW(ReadCapture(dir), InputError);
  j = CaptureToJson(c);
  j["cameras"][0]["T_table_cam"][0][3] = nullptr;
  WriteText(dir / "capture.json", j.dump());
  EXPECT_THROW(ReadCapture(dir), InputError);
  j = CaptureToJson(c);
  j["frames"][0]["camera"] = "nope";
  WriteText(dir / "capture.json", j.dump());
  EXPECT_THROW(ReadCapture(dir), InputError);
}

// Found by fuzz_capture (an hour's run, 2026-12-24): a height of 7.8e33 reached nlohmann's get<int>,
// whose cast of a float out of int's range is undefined behaviour (UBSan). A whole number written as a
// float still loads.
TEST(Capture, AnImageSizeThatIsNoWholeIntIsAnInputError) {
  const fs::path dir = TempDir("capture_size");
  Capture c = OneCameraCapture(dir);
  c.frames.push_back({"cam0", 0.0, "", "depth/x.png", ""});
  for (const std::string height : {"7777777777777777777777777777777724", "7.8e33", "-1e300", "24.5", "4294967320",
                                   "\"24\"", "null"}) {
    SCOPED_TRACE(height);
    nlohmann::json j = CaptureToJson(c);
    std::string text = j.dump();
    const std::string key = "\"height\":" + j["cameras"][0]["height"].dump();
    ASSERT_NE(text.find(key), std::string::npos);
    text.replace(text.find(key), key.size(), "\"height\":" + height);
    WriteText(dir / "capture.json", text);
    ExpectCaptureRefused(dir, "height");
  }
  nlohmann::json j = CaptureToJson(c);
  j["cameras"][0]["height"] = double(j["cameras"][0]["height"].get<int>());
  WriteText(dir / "capture.json", j.dump());
  EXPECT_EQ(ReadCapture(dir).cameras.at(0).intrinsics.height, c.cameras[0].intrinsics.height);
}

TEST(JsonInt, TakesWholeNumbersInIntsRangeOnly) {
  const nlohmann::json j = nlohmann::json::parse(R"({"a": 7, "b": 7.0, "c": 7.5, "d": 1e40, "e": 2147483648,
      "f": -2147483648, "g": 18446744073709551615, "h": "7", "l": [1, 2.0, 3], "m": [1, 1e20]})");
  EXPECT_EQ(JsonInt(j, "a"), 7);
  EXPECT_EQ(JsonInt(j, "b"), 7);
  EXPECT_EQ(JsonInt(j, "f"), -2147483647 - 1);
  for (const char* bad : {"c", "d", "e", "g", "h"}) EXPECT_THROW(JsonInt(j, bad), ValueError) << bad;
  EXPECT_THROW(JsonInt(j, "missing"), nlohmann::json::exception);
  EXPECT_EQ(JsonIntOr(j, "missing", 5), 5);
  EXPECT_THROW(JsonIntOr(j, "d", 5), ValueError);
  EXPECT_EQ(JsonInts(j, "l"), (std::vector<int>{1, 2, 3}));
  EXPECT_THROW(JsonInts(j, "m"), ValueError);
  EXPECT_THROW(JsonInts(j, "a"), ValueError);
}

// A frame's own T_cam_obj (a BOP scene) overrides the turntable formula, round-trips, and places the
// table where that pose implies; a non-rigid or NaN one is an InputError naming the file and frame.
TEST(Capture, FramePoseOverridesTheTurntable) {
  const fs::path dir = TempDir("capture_frame_pose");
  Capture c = OneCameraCapture(dir);
  const CaptureCamera cam = c.cameras[0];
  c.T_table_obj.translation() = Eigen::Vector3d(0.01, 0.02, 0);
  c.frames.push_back({"cam0", 30.0, "", "depth/a.png", ""});
  c.frames.push_back({"cam0", 30.0, "", "depth/b.png", ""});
  Eigen::Isometry3d T_own = LookAt({0.1, -0.4, 0.2}, {0, 0, 0.02}, Eigen::Vector3d::UnitZ()).inverse();
  c.frames[1].T_cam_obj = T_own;
  WriteCapture(c);
  const Capture back = ReadCapture(dir);
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_FALSE(back.frames[0].T_cam_obj.has_value());
  ASSERT_TRUE(back.frames[1].T_cam_obj.has_value());
  EXPECT_TRUE(back.has_frame_poses());
  EXPECT_TRUE(back.T_cam_obj(back.frames[1]).isApprox(T_own, 1e-15));
  // The formula for the frame without one, and the camera's own T_table_cam, bit for bit.
  EXPECT_TRUE(back.T_cam_obj(back.frames[0]).isApprox(
      cam.T_table_cam.inverse() * RotZ(M_PI / 6) * c.T_table_obj, 1e-15));
  EXPECT_EQ(back.T_table_cam(back.frames[0]).matrix(), back.cameras[0].T_table_cam.matrix());
  // The implied table: the formula run with it gives the frame's own pose back.
  const Eigen::Isometry3d T_table_cam = back.T_table_cam(back.frames[1]);
  EXPECT_TRUE((T_table_cam.inverse() * RotZ(M_PI / 6) * c.T_table_obj).isApprox(T_own, 1e-12));

  nlohmann::json j = CaptureToJson(back);
  j["frames"][1]["T_cam_obj"][0][1] = 0.3;  // shear
  WriteText(dir / "capture.json", j.dump());
  ExpectCaptureRefused(dir, "frame 1 (depth/b.png): T_cam_obj: not a rigid transform");  // sheared
  j = CaptureToJson(back);
  j["frames"][1]["T_cam_obj"][2][3] = "nan";
  WriteText(dir / "capture.json", j.dump());
  EXPECT_THROW(ReadCapture(dir), InputError);
}

// Stated symmetries (BOP's models_info.json, in metres): JSON round trip, and their expansion (what
// evaluate measures pose errors up to) holds every turn about a continuous axis through its offset.
TEST(Symmetries, RoundTripAndExpansion) {
  ObjectSymmetries s;
  s.discrete.push_back(RotZ(M_PI));
  s.discrete.back().translation() = Eigen::Vector3d(0.01, 0, 0);
  s.continuous.push_back({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.02, -0.01, 0)});
  const ObjectSymmetries back = SymmetriesFromJson(nlohmann::json::parse(SymmetriesToJson(s).dump()));
  ASSERT_EQ(back.discrete.size(), 1u);
  ASSERT_EQ(back.continuous.size(), 1u);
  EXPECT_TRUE(back.discrete[0].isApprox(s.discrete[0], 1e-15));
  EXPECT_TRUE(back.continuous[0].offset_m.isApprox(s.continuous[0].offset_m, 1e-15));
  const std::vector<Eigen::Isometry3d> all = ExpandSymmetries(back, 0.5);
  EXPECT_EQ(all.size(), 720u * 2);
  EXPECT_TRUE(all[0].isApprox(Eigen::Isometry3d::Identity()));
  // The turn by 37.25 deg about the axis is among them within a quarter step.
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = RotZ(37.25 * M_PI / 180).linear();
  turn.translation() = s.continuous[0].offset_m - turn.linear() * s.continuous[0].offset_m;
  // (a discrete symmetry composed with the opposite turn has the same rotation but moves the origin)
  const double bound_m = 0.26 * M_PI / 180 * 0.0224;  // a quarter step at the offset's 22.4 mm from the origin
  double best = 1e9;
  for (const auto& T : all)
    best = std::min(best, std::max(RotationAngle(T.linear(), turn.linear()) * 180 / M_PI / 0.26,
                                   (T.translation() - turn.translation()).norm() / bound_m));
  EXPECT_LT(best, 1.0);
  nlohmann::json bad = SymmetriesToJson(s);
  bad["continuous"][0]["axis"] = {0, 0, 0};
  EXPECT_THROW(SymmetriesFromJson(bad), ValueError);
  bad = SymmetriesToJson(s);
  bad["discrete"][0][0][0] = 2.0;
  EXPECT_THROW(SymmetriesFromJson(bad), ValueError);
}

TEST(Capture, ImageSizeMustMatchCamera) {
  const fs::path dir = TempDir("images");
  PinholeCamera cam;
  WritePng(dir / "d.png", cv::Mat(100, 100, CV_16U, cv::Scalar(500)));
  EXPECT_THROW(ReadDepthImage(dir / "d.png", cam), InputError);
  WritePng(dir / "ok.png", cv::Mat(cam.height, cam.width, CV_16U, cv::Scalar(500)));
  EXPECT_EQ(ReadDepthImage(dir / "ok.png", cam).at<uint16_t>(3, 3), 500);
  EXPECT_THROW(ReadDepthImage(dir / "missing.png", cam), InputError);
}

// Found by fuzz_depth_png (its empty seed): OpenCV's imdecode throws cv::Exception on no bytes, which left
// the CLI as exit 1 with OpenCV's assertion text instead of exit 3 naming the file.
TEST(Capture, EmptyImageFilesAreInputErrorsNamingTheFile) {
  const fs::path dir = TempDir("empty_images");
  PinholeCamera cam;
  WriteText(dir / "d.png", "");
  for (const auto& read : {ReadDepthImage, ReadMaskImage, ReadColorImage}) {
    try {
      read(dir / "d.png", cam);
      ADD_FAILURE() << "an empty image loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("d.png"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("empty file"), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not an InputError: " << e.what();
    }
  }
}

// Found by fuzz_mask_png: 128 bytes and "DICM" made imdecode hand a "mask.png" to GDCM's DICOM reader,
// whose assertion aborted the process. Only PNG and JPEG bytes reach a decoder.
TEST(Capture, ImageBytesOfAnotherFormatAreInputErrors) {
  const fs::path dir = TempDir("dicom_mask");
  std::string dicom(133, '\xff');
  dicom[0] = '\x89';
  dicom[51] = '$';
  dicom.replace(126, 7, "PNDICM\x1a");
  WriteText(dir / "mask.png", dicom);
  PinholeCamera cam;
  try {
    ReadMaskImage(dir / "mask.png", cam);
    ADD_FAILURE() << "DICOM bytes loaded as a mask";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a PNG or JPEG"), std::string::npos) << e.what();
  }
}

TEST(GraspFile, RoundTripKeepsExtrasAndRejectsBadPoses) {
  const fs::path dir = TempDir("grasps");
  GraspFile g;
  g.gripper = "robotiq_2f85";
  g.object = "cracker";
  GraspRecord r;
  r.T_obj_grasp = RotZ(0.5);
  r.T_obj_grasp.translation() = Eigen::Vector3d(0, 0, 0.2);
  r.width_m = 0.06;
  r.extra["quality"] = {{"epsilon", 0.1}};
  g.grasps.push_back(r);
  WriteGraspFile(dir / "grasps.json", g);
  const GraspFile back = ReadGraspFile(dir / "grasps.json");
  ASSERT_EQ(back.grasps.size(), 1u);
  EXPECT_TRUE(back.grasps[0].T_obj_grasp.isApprox(r.T_obj_grasp, 1e-12));
  EXPECT_DOUBLE_EQ(back.grasps[0].extra["quality"]["epsilon"].get<double>(), 0.1);

  nlohmann::json j = ReadJsonFile(dir / "grasps.json");
  j["grasps"][0]["T_obj_grasp"][0][0] = 3.0;
  WriteText(dir / "bad.json", j.dump());
  try {
    ReadGraspFile(dir / "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grasp 0: T_obj_grasp"), std::string::npos) << e.what();
  }

  ExemplarFile e{"box", "cracker", "robotiq_2f85", r, {}};
  WriteExemplarFile(dir / "exemplar.json", e);
  EXPECT_EQ(ReadExemplarFile(dir / "exemplar.json").rule, "box");
}

// sim.json through the one reader every consumer uses (export acronym, exemplar, report). settings.options
// holds YAML text, so numbers there arrive as strings: text that is no number at all ("abc", "1e999") was
// a std::invalid_argument / std::out_of_range from std::stod, escaping as an unnamed crash of the CLI.
TEST(SimFile, ReadsOutcomesInGraspOrderAndNamesTheFileOfABadOne) {
  const fs::path dir = TempDir("sim_file");
  nlohmann::json good = gf::testing::FakeSim(4, "robotiq_2f85");
  WriteJsonFile(dir / "sim.json", good);
  const SimFile s = ReadSimFile(dir / "sim.json", 4);
  ASSERT_EQ(s.results.size(), 4u);
  EXPECT_FALSE(s.results[0].success);
  EXPECT_EQ(s.results[0].reason, "slipped");
  EXPECT_TRUE(s.results[1].success);
  EXPECT_EQ(s.successes(), 2u);
  ASSERT_TRUE(s.settings);
  EXPECT_EQ(s.settings->gripper, "robotiq_2f85");
  EXPECT_DOUBLE_EQ(s.settings->mass_kg, 0.25);
  EXPECT_DOUBLE_EQ(s.settings->object_friction, 0.8);
  EXPECT_EQ(ReadSimFile(dir / "sim.json").results.size(), 4u);  // no count expected
  nlohmann::json outcomes_only = good;
  outcomes_only.erase("settings");
  WriteJsonFile(dir / "outcomes.json", outcomes_only);
  EXPECT_FALSE(ReadSimFile(dir / "outcomes.json", 4).settings);

  auto bad = [&](const std::string& name, const nlohmann::json& j, const std::string& key,
                 std::optional<size_t> n = 4) {
    WriteJsonFile(dir / name, j);
    try {
      ReadSimFile(dir / name, n);
      ADD_FAILURE() << name << " was read";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(name), std::string::npos) << what;
      EXPECT_NE(what.find(key), std::string::npos) << name << ": " << what;
    }
  };
  bad("count.json", good, "3 grasps", 3);
  nlohmann::json j = good;
  j["settings"]["options"]["object_friction"] = "abc";
  bad("friction_text.json", j, "object_friction");
  j = good;
  j["settings"]["mass_kg"] = "1e999";
  bad("mass_huge.json", j, "mass_kg");
  j = good;
  j["settings"]["mass_kg"] = -1;
  bad("mass_negative.json", j, "mass_kg");
  j = good;
  std::swap(j["results"][0], j["results"][1]);
  bad("order.json", j, "grasp order");
  j = good;
  j["results"][2] = 7;
  bad("not_object.json", j, "results[2]");
  j = good;
  j["results"][1]["reason"] = 3;
  bad("reason.json", j, "reason");
}

// EncodePngFast is our own deflate (literals and runs of the previous byte, dynamic Huffman codes): every
// image decodes (libpng through OpenCV) to exactly its pixels, whatever the type, size, memory layout or
// content: random bytes (literals only, spread over many blocks), all zeros and a constant (runs only),
// a frame-like mix of both, a view into a larger image (rows not contiguous), 1 x 1 and one column.
TEST(PngFast, DecodesToExactlyThePixels) {
  cv::RNG rng(7);
  auto random = [&](int rows, int cols, int type) {
    cv::Mat m(rows, cols, type);
    rng.fill(m, cv::RNG::UNIFORM, 0, type == CV_16UC1 ? 65536 : 256);
    return m;
  };
  cv::Mat frame = cv::Mat::zeros(480, 640, CV_8UC3);
  random(200, 300, CV_8UC3).copyTo(frame(cv::Rect(200, 100, 300, 200)));
  frame(cv::Rect(0, 400, 640, 80)).setTo(cv::Scalar(90, 100, 110));
  cv::Mat depth = cv::Mat::zeros(480, 640, CV_16UC1);
  rng.fill(depth(cv::Rect(100, 50, 400, 300)), cv::RNG::NORMAL, 800, 20);
  const std::vector<std::pair<std::string, cv::Mat>> images = {
      {"random colour", random(480, 640, CV_8UC3)},
      {"random depth", random(480, 640, CV_16UC1)},
      {"random grey", random(123, 77, CV_8UC1)},
      {"zeros", cv::Mat::zeros(480, 640, CV_8UC3)},
      {"constant", cv::Mat(480, 640, CV_8UC1, cv::Scalar(255))},
      {"constant depth", cv::Mat(64, 64, CV_16UC1, cv::Scalar(0x1234))},
      {"frame", frame},
      {"depth frame", depth},
      {"view", frame(cv::Rect(3, 5, 301, 397))},
      {"1x1", cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3))},
      {"one column", random(300, 1, CV_16UC1)}};
  for (const auto& [name, image] : images) {
    const std::string png = EncodePngFast(image);
    const cv::Mat decoded = cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<char*>(png.data())),
                                         cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(decoded.empty()) << name;
    ASSERT_EQ(decoded.type(), image.type()) << name;
    ASSERT_EQ(decoded.size(), image.size()) << name;
    EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0) << name;
  }
}

// Depth noise about one value (Sub-filtered: small differences, a few very frequent bytes and a long
// tail of rare ones) makes unlimited Huffman codes 16-17 bits deep in some blocks; deflate allows 15,
// so the encoder's length limit is what keeps this decodable (without it libpng reports "invalid
// literal/lengths set").
TEST(PngFast, SkewedBytesStayWithinDeflatesCodeLengths) {
  cv::Mat depth(480, 640, CV_16UC1);
  cv::RNG(11).fill(depth, cv::RNG::NORMAL, 800, 30);
  const std::string png = EncodePngFast(depth);
  const cv::Mat decoded =
      cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8U, const_cast<char*>(png.data())), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(cv::norm(decoded, depth, cv::NORM_INF), 0);
}

// DecodePngFast gives OpenCV's pixels for every PNG on its path, whoever wrote it: our encoder (Sub
// only) and libpng at every zlib level and strategy, whose adaptive filtering uses all five row filters
// (None, Sub, Up, Average, Paeth), several IDAT chunks included; and declines, leaving `out` alone,
// whatever is off its path (interlaced, a palette, 16-bit colour, a flag that converts).
TEST(PngFastDecode, GivesOpenCvsPixelsAndDeclinesTheRest) {
  cv::RNG rng(5);
  cv::Mat colour(97, 131, CV_8UC3), grey(61, 173, CV_8UC1), depth(120, 90, CV_16UC1);
  rng.fill(colour, cv::RNG::NORMAL, 128, 40);
  cv::GaussianBlur(colour, colour, {5, 5}, 2);  // smooth: Up, Average and Paeth win rows
  rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  rng.fill(depth, cv::RNG::NORMAL, 900, 25);
  depth(cv::Rect(0, 0, 40, 60)).setTo(0);
  auto bytes_of = [](const std::vector<uchar>& v) { return std::string(v.begin(), v.end()); };
  auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0;
  };
  int checked = 0;
  for (const cv::Mat& image : {colour, grey, depth}) {
    std::vector<std::string> files = {EncodePngFast(image)};
    for (int level : {1, 6, 9})
      for (int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_FILTERED}) {
        std::vector<uchar> v;
        ASSERT_TRUE(cv::imencode(".png", image, v, {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy}));
        files.push_back(bytes_of(v));
      }
    for (const std::string& png : files)
      for (int flags : {cv::IMREAD_UNCHANGED, cv::IMREAD_GRAYSCALE, cv::IMREAD_COLOR, cv::IMREAD_ANYDEPTH}) {
        const cv::Mat expected = cv::imdecode(cv::Mat(1, int(png.size()), CV_8U, const_cast<char*>(png.data())), flags);
        cv::Mat fast;
        const bool on_path = (image.type() == CV_8UC3 && (flags == cv::IMREAD_COLOR || flags == cv::IMREAD_UNCHANGED)) ||
                             (image.type() == CV_8UC1 && flags != cv::IMREAD_COLOR) ||
                             (image.type() == CV_16UC1 && (flags == cv::IMREAD_UNCHANGED || flags == cv::IMREAD_ANYDEPTH));
        ASSERT_EQ(DecodePngFast(png, flags, &fast), on_path) << image.type() << " flags " << flags;
        if (!on_path) {
          EXPECT_TRUE(fast.empty());
          continue;
        }
        EXPECT_TRUE(same(fast, expected)) << image.type() << " flags " << flags;
        ++checked;
      }
  }
  EXPECT_EQ(checked, 7 * (2 + 3 + 2));
  // libpng splits IDAT at 8 kB: the random grey image's level-1 file has several chunks.
  {
    cv::Mat big(400, 400, CV_8UC1);
    rng.fill(big, cv::RNG::UNIFORM, 0, 256);
    std::vector<uchar> v;
    cv::imencode(".png", big, v);
    const std::string png = bytes_of(v);
    size_t idats = 0;
    for (size_t at = png.find("IDAT"); at != std::string::npos; at = png.find("IDAT", at + 4)) ++idats;
    ASSERT_GT(idats, 1u);
    cv::Mat fast;
    ASSERT_TRUE(DecodePngFast(png, cv::IMREAD_UNCHANGED, &fast));
    EXPECT_TRUE(same(fast, big));
  }
  // Off the path: 16-bit colour, 1-bit grey (OpenCV's bilevel PNG), interlace (the IHDR byte flipped;
  // CRCs are the caller's check, not this function's).
  cv::Mat deep(10, 10, CV_16UC3, cv::Scalar(1, 2, 3)), out;
  std::vector<uchar> v;
  cv::imencode(".png", deep, v);
  EXPECT_FALSE(DecodePngFast(bytes_of(v), cv::IMREAD_UNCHANGED, &out));
  cv::imencode(".png", cv::Mat(10, 10, CV_8UC1, cv::Scalar(255)), v, {cv::IMWRITE_PNG_BILEVEL, 1});
  EXPECT_FALSE(DecodePngFast(bytes_of(v), cv::IMREAD_UNCHANGED, &out));
  std::string interlaced = EncodePngFast(grey);
  interlaced[28] = 1;
  EXPECT_FALSE(DecodePngFast(interlaced, cv::IMREAD_UNCHANGED, &out));
  EXPECT_TRUE(out.empty());
  // A file cut inside its IDAT chunk, and one whose IDAT inflates to less than the image (its first
  // row given as the whole image's height), are declined too, for OpenCV to report.
  const std::string whole = EncodePngFast(depth);
  EXPECT_FALSE(DecodePngFast(whole.substr(0, whole.size() / 2), cv::IMREAD_UNCHANGED, &out));
  std::string taller = whole;
  taller[22] = 1;  // height 120 -> 376 (0x178): the stream holds 120 rows
  EXPECT_FALSE(DecodePngFast(taller, cv::IMREAD_UNCHANGED, &out));
  EXPECT_TRUE(out.empty());
}

// Runs cost one symbol each: a 640 x 480 colour frame of zeros is a few kB (zlib's level 1 with Z_RLE
// wrote 1,758 bytes), not the ~115 kB of one literal a byte.
TEST(PngFast, RunsOfZerosAreCheap) {
  EXPECT_LT(EncodePngFast(cv::Mat::zeros(480, 640, CV_8UC3)).size(), 4000u);
}

// labels merge writes a merged dataset's manifest on its threads, in chunks of lines: the file must be
// the same bytes, lines in the samples' order, whatever the threads (more samples than one chunk).
TEST(Manifest, WrittenTheSameOnAnyThreadCountInTheSamplesOrder) {
  std::vector<gf::LabelSample> samples(1000);
  for (size_t i = 0; i < samples.size(); ++i) {
    gf::LabelSample& s = samples[i];
    s.id = "obj_" + std::to_string(i % 7) + "/view_" + std::to_string(i);
    s.object = "obj_" + std::to_string(i % 7);
    s.split = i % 10 == 0 ? "val" : "train";
    s.T_cam_obj.translation() = Eigen::Vector3d(0.001 * i, -0.002 * i, 0.5);
    s.T_cam_grasp = s.T_cam_obj * Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ());
  }
  const auto dir = gf::testing::TempDir("manifest_threads");
  std::vector<std::string> bytes;
  for (int threads : {1, 2, 3}) {
    const auto file = dir / ("m" + std::to_string(threads) + ".jsonl");
    gf::WriteManifest(file, samples, threads);
    std::ifstream in(file, std::ios::binary);
    bytes.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_EQ(bytes[0], bytes[1]);
  EXPECT_EQ(bytes[0], bytes[2]);
  const std::vector<gf::LabelSample> back = gf::ReadLabelManifest(dir / "m2.jsonl", 2);
  ASSERT_EQ(back.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(back[i].id, samples[i].id);
    EXPECT_TRUE(back[i].T_cam_grasp.isApprox(samples[i].T_cam_grasp, 1e-12)) << i;
  }
}
