#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/transform.h"
#include "core/json_io.h"
#include "io/capture.h"
#include "io/cloud_io.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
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

// Found by fuzz/ (cloud, mesh_ply): a PLY header declaring 4e9 points made PCL allocate 96 GB (out of
// memory), one cut before end_header made assimp's reader loop forever (the prefixes above).
TEST(PlyHeader, DeclaredCountsBeyondTheFileAreInputErrors) {
  const fs::path dir = TempDir("plyheader");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                           "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  WriteText(dir / "cloud.ply", head + "0 0 0 0 0 1\n");
  WriteText(dir / "mesh.ply", head + "element face 1\nproperty list uchar int vertex_indices\n0 0 0 0 0 1\n3 0 0 0\n");
  WriteText(dir / "header_cut.ply", head.substr(0, head.size() - 5));
  for (const char* name : {"cloud.ply", "mesh.ply", "header_cut.ply"}) {
    for (int reader = 0; reader < 2; ++reader) {
      try {
        if (reader == 0) ReadCloud(dir / name);
        else LoadMesh(dir / name);
        ADD_FAILURE() << name << " loaded";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("PLY header"), std::string::npos) << e.what();
      }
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

TEST(Capture, RoundTripAndPoseComposition) {
  const fs::path dir = TempDir("capture");
  Capture c;
  c.dir = dir;
  CaptureCamera cam;
  cam.id = "cam0";
  cam.T_table_cam = LookAt({0.5, 0, 0.3}, {0, 0, 0.05}, Eigen::Vector3d::UnitZ());
  c.cameras.push_back(cam);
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
