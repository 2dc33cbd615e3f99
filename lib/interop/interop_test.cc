// ACRONYM export: the gripper frame against ACRONYM's published Panda geometry, files read back by an
// independent reader (scripts/check_acronym_export.py, h5py), bad input (speed: bench export).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_io.h"
#include "core/transform.h"
#include "gripper/gripper.h"
#include "interop/acronym.h"
#include "io/grasp_file.h"
#include "io/mesh_io.h"
#include "testing/grasp_files.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

using gf::testing::FakeSim;
using gf::testing::RandomGrasps;
using gf::testing::RunShell;
using Shell = gf::testing::CliResult;

// The independent reader: h5py, as ACRONYM's tools read the file, against grasps.json and sim.json.
Shell CheckWithH5py(const fs::path& h5, const fs::path& grasps, const fs::path& sim, double base_offset,
                    const std::string& up = "z") {
  return RunShell(std::string(GF_SYSTEM_PYTHON3) + " " + GF_SOURCE_DIR + "/scripts/check_acronym_export.py " +
                  h5.string() + " --grasps " + grasps.string() + " --sim " + sim.string() +
                  " --base-offset " + std::to_string(base_offset) + " --up " + up + " --tol 1e-9");
}

// The Panda's pads and palm, carried into ACRONYM's frame, sit where ACRONYM's own gripper model has
// them (its collision mesh data/franka_gripper_collision_mesh.stl and grasp marker, measured: finger
// inner faces at x = +-0.0399 fully open, fingertips at z = 0.1122, the hand body from z = -0.0259 to
// 0.066). This checks both the YAML's geometry and the frame conversion against the published one.
TEST(AcronymFrame, PandaPadsAndPalmWhereAcronymHasThem) {
  const GripperModel g = LoadGripper(FindGripperFile("franka_panda"));
  EXPECT_DOUBLE_EQ(g.stroke_max_m, 0.08);
  EXPECT_DOUBLE_EQ(AcronymBaseOffset("franka_panda"), 0.1034);
  EXPECT_EQ(AcronymBaseOffset("robotiq_2f85"), 0.0);
  const Eigen::Isometry3d T_acronym_grasp = AcronymGripperInToolFrame(AcronymBaseOffset(g.name)).inverse();
  // Our tool origin is ACRONYM's TCP.
  EXPECT_LT((T_acronym_grasp.translation() - Eigen::Vector3d(0, 0, 0.1034)).norm(), 1e-12);
  int pads = 0;
  for (const auto& box : GripperBoxes(g, g.stroke_max_m)) {
    const Eigen::Isometry3d T_acronym_box = T_acronym_grasp * box.T_grasp_box;
    const Eigen::Vector3d c = T_acronym_box.translation();
    const Eigen::Vector3d h = (T_acronym_box.linear() * box.half_extents_m).cwiseAbs();
    if (box.part == GripperBox::Part::kPad) {
      ++pads;
      EXPECT_NEAR(std::abs(c.x()) - h.x(), 0.0399, 0.0005) << "inner face";
      EXPECT_NEAR(c.z() + h.z(), 0.1122, 0.001) << "fingertip";
      EXPECT_NEAR(h.y(), 0.0105, 1e-9) << "finger width";
      EXPECT_NEAR(c.y(), 0.0, 1e-12);
      // The closing axis is ACRONYM's x: the pad at our +y side is at ACRONYM's +x.
      EXPECT_GT(c.x() * box.side, 0.0);
    }
    if (box.part == GripperBox::Part::kFinger) EXPECT_NEAR(std::abs(c.x()) + h.x(), 0.0664, 0.0005) << "outer face";
    if (box.part == GripperBox::Part::kPalm) {
      EXPECT_NEAR(c.z() + h.z(), 0.066, 0.0005) << "hand body front";
      EXPECT_NEAR(c.z() - h.z(), -0.0259, 0.0005) << "hand body back";
      EXPECT_NEAR(2 * h.x(), 0.2044, 0.0005) << "hand width along ACRONYM's x";
    }
  }
  EXPECT_EQ(pads, 2);
}

// grasps -> sim -> export acronym with the Panda through the binary; h5py reads the same transforms
// (1e-9) and success flags; the exported frames close across the box (ACRONYM's x along a face normal)
// with the TCP inside it.
TEST(ExportAcronym, PandaGraspsSimulatedAndReadBackByH5py) {
  const fs::path dir = testing::TempDir("export_acronym");
  const Eigen::Vector3d size(0.05, 0.09, 0.12);
  SaveMesh(dir / "box.ply", testing::MakeBox(size, 2));
  const std::string d = dir.string() + "/";
  auto run = [](const std::string& args) {
    const testing::CliResult r = testing::RunGraspforge(args);
    return Shell{r.code, r.out + r.err};
  };
  const Shell g = run("grasps --quiet --gripper franka_panda --mesh " + d + "box.ply --object box --count 12 --out " +
                      d + "g.json");
  ASSERT_EQ(g.code, 0) << g.out;
  const Shell s = run("sim --quiet --gripper franka_panda --mesh " + d + "box.ply --grasps " + d + "g.json --out " + d +
                      "s.json");
  ASSERT_EQ(s.code, 0) << s.out;
  std::printf("%s", s.out.c_str());
  const Shell e = run("export acronym --grasps " + d + "g.json --sim " + d + "s.json --mesh " + d + "box.ply --out " +
                      d + "box.h5");
  ASSERT_EQ(e.code, 0) << e.out;
  std::printf("%s", e.out.c_str());
  ASSERT_TRUE(fs::is_regular_file(dir / "box.h5"));
  EXPECT_TRUE(fs::is_regular_file(dir / "export.options.yaml"));

  const Shell check = CheckWithH5py(dir / "box.h5", dir / "g.json", dir / "s.json", 0.1034);
  EXPECT_EQ(check.code, 0) << check.out;
  std::printf("h5py: %s", check.out.c_str());
  const nlohmann::json report = nlohmann::json::parse(check.out);
  EXPECT_EQ(report.at("gripper_type"), "panda");
  EXPECT_EQ(report.at("grasps"), 12);

  // The frames mean what ACRONYM means: fingers along x, approach +z, the pads' centre at z = 0.1034.
  const GraspFile grasps = ReadGraspFile(dir / "g.json");
  const Eigen::Isometry3d T_grasp_acronym = AcronymGripperInToolFrame(0.1034);
  for (const auto& gr : grasps.grasps) {
    const Eigen::Isometry3d T_obj_acronym = gr.T_obj_grasp * T_grasp_acronym;
    const Eigen::Vector3d tcp = T_obj_acronym * Eigen::Vector3d(0, 0, 0.1034);
    EXPECT_LE(std::abs(tcp.x()), 0.5 * size.x() + 1e-3);
    EXPECT_LE(std::abs(tcp.y()), 0.5 * size.y() + 1e-3);
    EXPECT_GE(tcp.z(), -1e-3);
    EXPECT_LE(tcp.z(), size.z() + 1e-3);
    // The planner's contacts lie on ACRONYM's Panda finger pads: at x = -+width/2 (our side -1 pad is
    // ACRONYM's -x finger), within the pad's 21 mm width about y = 0 and its length about z = 0.1034.
    for (const auto& contact : gr.extra.at("contacts")) {
      const Eigen::Vector3d p(contact.at("point")[0].get<double>(), contact.at("point")[1].get<double>(),
                              contact.at("point")[2].get<double>());
      const Eigen::Vector3d c = T_obj_acronym.inverse() * p;
      EXPECT_NEAR(c.x(), contact.at("side").get<int>() * 0.5 * gr.width_m, 1e-3) << c.transpose();
      EXPECT_LE(std::abs(c.y()), 0.0105 + 1e-6) << c.transpose();
      EXPECT_LE(std::abs(c.z() - 0.1034), 0.00925 + 1e-6) << c.transpose();
    }
  }
}

TEST(ExportAcronym, BadInputExitsThreeNamingTheFileAndWritesNothing) {
  const fs::path dir = testing::TempDir("export_acronym_bad");
  SaveMesh(dir / "box.ply", testing::MakeBox({0.05, 0.09, 0.12}));
  WriteGraspFile(dir / "g.json", RandomGrasps(5, "franka_panda", 3));
  WriteGraspFile(dir / "r.json", RandomGrasps(5, "robotiq_2f85", 3));
  nlohmann::json good = FakeSim(5, "franka_panda");
  WriteJsonFile(dir / "s.json", good);
  nlohmann::json shorter = good;
  shorter["results"].erase(shorter["results"].end() - 1);
  WriteJsonFile(dir / "short.json", shorter);
  nlohmann::json not_bool = good;
  not_bool["results"][2]["success"] = 1;
  WriteJsonFile(dir / "notbool.json", not_bool);
  nlohmann::json other = good;
  other["settings"]["gripper"] = "robotiq_2f85";
  WriteJsonFile(dir / "other.json", other);
  nlohmann::json no_mass = good;
  no_mass["settings"].erase("mass_kg");
  WriteJsonFile(dir / "nomass.json", no_mass);
  std::ofstream(dir / "nan.json") << R"({"gripper":"franka_panda","object":"x","grasps":[{"T_obj_grasp":)"
                                  << R"([[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]],"width_m":0.05}]})";
  std::ofstream(dir / "flat.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                     "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::ofstream(dir / "out.h5") << "earlier";  // a failed export leaves an earlier file as it was
  const std::string d = dir.string() + "/";
  struct Case {
    std::string grasps, sim, mesh, named, key;
    int code;
  };
  const std::vector<Case> cases = {
      {"g.json", "short.json", "box.ply", "short.json", "results", 3},
      {"g.json", "notbool.json", "box.ply", "notbool.json", "success", 3},
      {"g.json", "other.json", "box.ply", "other.json", "settings.gripper", 3},
      {"g.json", "nomass.json", "box.ply", "nomass.json", "mass_kg", 3},
      {"g.json", "none.json", "box.ply", "none.json", "", 3},
      {"nan.json", "s.json", "box.ply", "nan.json", "", 3},
      {"g.json", "s.json", "none.ply", "none.ply", "", 3},
      {"g.json", "s.json", "flat.ply", "flat.ply", "volume", 3},
      {"r.json", "other.json", "box.ply", "", "--base-offset-m", 2},  // no published base for the Robotiq
  };
  for (const auto& c : cases) {
    const testing::CliResult r = testing::RunGraspforge("export acronym --grasps " + d + c.grasps + " --sim " + d +
                                                        c.sim + " --mesh " + d + c.mesh + " --out " + d + "out.h5");
    const std::string said = r.out + r.err;
    EXPECT_EQ(r.code, c.code) << c.grasps << " " << c.sim << " " << c.mesh << ": " << said;
    EXPECT_NE(said.find(c.named), std::string::npos) << said;
    EXPECT_NE(said.find(c.key), std::string::npos) << said;
    EXPECT_EQ(ReadText(dir / "out.h5"), "earlier") << c.sim;
  }
  int leftovers = 0;  // WriteAtomic's temporaries are named .out.tmp-<pid>-<n>.h5
  for (const auto& entry : fs::directory_iterator(dir)) leftovers += entry.path().filename().string().find(".out.") == 0;
  EXPECT_EQ(leftovers, 0) << "temporary files left behind";
}

// 2,000 grasps (the size of the issue's speed criterion, measured by `graspforge bench export`) read
// back by h5py. A centimetre, y-up mesh, so --scale and --up are checked too.
TEST(ExportAcronym, TwoThousandGraspsReadBackByH5py) {
  const fs::path dir = testing::TempDir("export_acronym_2000");
  TriMesh cm = testing::MakeBox({0.05, 0.12, 0.09}, 4);  // y-up: 12 cm tall
  cm.V *= 100.0;
  SaveMesh(dir / "box_cm.obj", cm);
  WriteGraspFile(dir / "g.json", RandomGrasps(2000, "franka_panda", 11));
  WriteJsonFile(dir / "s.json", FakeSim(2000, "franka_panda"));
  AcronymExportOptions o;
  o.mesh.scale = 0.01;
  o.mesh.up = UpAxis::kY;
  o.object_file = "meshes/Box/box_cm.obj";
  const AcronymExportSummary s = ExportAcronym(dir / "g.json", dir / "s.json", dir / "box_cm.obj", dir / "box.h5", o);
  EXPECT_EQ(s.grasps, 2000u);
  EXPECT_EQ(s.successes, 2000u - 667u);
  const Shell check = CheckWithH5py(dir / "box.h5", dir / "g.json", dir / "s.json", 0.1034, "y");
  EXPECT_EQ(check.code, 0) << check.out;
  std::printf("h5py: %s", check.out.c_str());
  const nlohmann::json report = nlohmann::json::parse(check.out);
  EXPECT_EQ(report.at("object_file"), "meshes/Box/box_cm.obj");
  EXPECT_DOUBLE_EQ(report.at("scale").get<double>(), 0.01);
}

}  // namespace
}  // namespace gf
