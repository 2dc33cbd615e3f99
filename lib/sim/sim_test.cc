#include "sim/sim.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/json_io.h"
#include "io/mesh_io.h"
#include "sim/validate_labels.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "core/transform.h"
#include "core/random.h"
#ifdef GF_HAVE_OBJECTS
#include "objects/objects.h"
#endif

namespace fs = std::filesystem;

namespace gf {
namespace {

GripperModel Gripper() { return LoadGripper(std::string(GF_SOURCE_DIR) + "/configs/grippers/robotiq_2f85.yaml"); }

/// Top-down grasp (approach along -z of the object) at p, closing along the horizontal `closing`.
Eigen::Isometry3d TopDown(const Eigen::Vector3d& p, const Eigen::Vector3d& closing) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d approach(0, 0, -1);
  T.linear().col(0) = closing.normalized().cross(approach);
  T.linear().col(1) = closing.normalized();
  T.linear().col(2) = approach;
  T.translation() = p;
  return T;
}

std::vector<GraspRecord> Records(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<GraspRecord> out(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) out[i].T_obj_grasp = poses[i];
  return out;
}

struct BoxCase {
  std::string name;
  Eigen::Vector3d size;
  double mass_kg;
  TriMesh mesh;
};

std::vector<BoxCase> YcbBoxes() {
  std::vector<BoxCase> out;
#ifdef GF_HAVE_OBJECTS
  for (const auto& name : YcbBoxNames()) out.push_back({name, YcbBoxSize(name), YcbBoxMassKg(name), MakeYcbBox(name)});
#else
  const std::vector<std::pair<std::string, Eigen::Vector3d>> sizes = {
      {"cracker", {0.060, 0.158, 0.210}}, {"sugar", {0.038, 0.089, 0.175}}, {"pudding", {0.035, 0.110, 0.089}},
      {"gelatin", {0.028, 0.085, 0.073}}, {"potted_meat", {0.050, 0.097, 0.082}}};
  const double masses[] = {0.411, 0.514, 0.187, 0.097, 0.370};
  for (size_t i = 0; i < sizes.size(); ++i)
    out.push_back({sizes[i].first, sizes[i].second, masses[i], testing::MakeBox(sizes[i].second, 4)});
#endif
  return out;
}

TEST(Sim, DefaultOptionsAreValid) {
  EXPECT_EQ(SimOptions{}.Check(), "");
  SimOptions bad;
  EXPECT_THROW(ApplyOptionOverrides({{"object.collision", "mesh"}}, &bad), UsageError);
  bad = SimOptions{};
  bad.time_step_s = 0;
  EXPECT_NE(bad.Check(), "");
}

// Acceptance: on each YCB box a centred top-down grasp across the thinner side lifts it in 10 of 10
// seeds; the same grasp 5 cm beyond the box's end finds nothing; a grasp across a side wider than
// the stroke collides on the approach.
TEST(Sim, YcbBoxes) {
  const GripperModel g = Gripper();
  for (const auto& box : YcbBoxes()) {
    SCOPED_TRACE(box.name);
    SimObjectOptions oo;
    oo.mass_kg = box.mass_kg;
    const SimObject object = MakeSimObject(box.mesh, oo);
    EXPECT_EQ(object.collision, ObjectCollision::kConvex);
    EXPECT_NEAR(object.mass.mass_kg, box.mass_kg, 1e-9);
    const double z = box.size.z() - 0.025;
    const auto centred = Records({TopDown({0, 0, z}, {1, 0, 0})});
    for (uint64_t seed = 0; seed < 10; ++seed) {
      const auto r = SimulateGrasps(object, centred, g, SimOptions{}, seed, 1);
      EXPECT_TRUE(r[0].success) << "seed " << seed << ": " << r[0].reason << " lifted " << r[0].lifted_m;
      EXPECT_GT(r[0].lifted_m, 0.15);
      EXPECT_NEAR(r[0].width_m, box.size.x(), 0.006);
    }
    const Eigen::Vector3d wide = box.size.y() > g.stroke_max_m + 0.002 ? Eigen::Vector3d(0, 1, 0)
                                                                       : Eigen::Vector3d(box.size.x(), box.size.y(), 0);
    const auto bad = Records({TopDown({0, 0.5 * box.size.y() + 0.05, z}, {1, 0, 0}), TopDown({0, 0, z}, wide)});
    const auto r = SimulateGrasps(object, bad, g, SimOptions{}, 7, 1);
    EXPECT_FALSE(r[0].success);
    EXPECT_EQ(r[0].reason, "nothing_between_pads");
    EXPECT_FALSE(r[1].success);
    EXPECT_EQ(r[1].reason, "collision_on_approach");
  }
}

TriMesh Mug() {
#ifdef GF_HAVE_OBJECTS
  return MakeMug(MugParams{});
#else
  return testing::MakeCup();
#endif
}

// Acceptance: on a mug a rim grasp (one pad inside the cup) lifts it; a grasp across the full body
// (wider than the stroke) fails.
TEST(Sim, Mug) {
  const GripperModel g = Gripper();
  const MugParams mug;
  SimObjectOptions oo;
  oo.mass_kg = 0.35;
  const SimObject object = MakeSimObject(Mug(), oo);
  EXPECT_EQ(object.collision, ObjectCollision::kVoxel);
  EXPECT_LT(object.convexity, 0.6);
  const double r_wall = mug.outer_radius_m - 0.5 * mug.wall_m;
  const double z = mug.height_m - 0.015;
  // Rim grasps on the -x side (away from the handle) and on the +y side, closing radially.
  const auto grasps = Records({TopDown({-r_wall, 0, z}, {1, 0, 0}), TopDown({0, r_wall, z}, {0, 1, 0}),
                               TopDown({0, 0, z}, {1, 0, 0}), TopDown({0, 0, 0.5 * mug.height_m}, {0, 1, 0})});
  // The last one is a horizontal approach from -x... built below.
  std::vector<GraspRecord> all = grasps;
  Eigen::Isometry3d side = Eigen::Isometry3d::Identity();
  side.linear().col(2) = Eigen::Vector3d(0, -1, 0);  // approach from +y toward -y
  side.linear().col(1) = Eigen::Vector3d(1, 0, 0);   // closing across the body along x
  side.linear().col(0) = side.linear().col(1).cross(side.linear().col(2));
  side.translation() = Eigen::Vector3d(0, 0, 0.5 * mug.height_m);
  all[3].T_obj_grasp = side;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const auto r = SimulateGrasps(object, all, g, SimOptions{}, seed, 2);
    EXPECT_TRUE(r[0].success) << r[0].reason << " lifted " << r[0].lifted_m;
    EXPECT_NEAR(r[0].width_m, mug.wall_m, 0.004);
    EXPECT_TRUE(r[1].success) << r[1].reason << " lifted " << r[1].lifted_m;
    EXPECT_FALSE(r[2].success);
    EXPECT_EQ(r[2].reason, "collision_on_approach");
    EXPECT_FALSE(r[3].success);
    EXPECT_EQ(r[3].reason, "collision_on_approach");
  }
}

TEST(Sim, DeterministicForAnyThreadCount) {
  const GripperModel g = Gripper();
  const SimObject object = MakeSimObject(testing::MakeBox({0.05, 0.12, 0.10}, 4));
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 8; ++i) poses.push_back(TopDown({0.004 * i - 0.016, 0.01 * i - 0.04, 0.075}, {1, 0.1 * i, 0}));
  const auto grasps = Records(poses);
  const auto a = SimulateGrasps(object, grasps, g, SimOptions{}, 3, 1);
  const auto b = SimulateGrasps(object, grasps, g, SimOptions{}, 3, 2);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].success, b[i].success);
    EXPECT_EQ(a[i].reason, b[i].reason);
    EXPECT_EQ(a[i].lifted_m, b[i].lifted_m);
    EXPECT_EQ(a[i].slip_m, b[i].slip_m);
  }
}

TEST(Sim, ShakeDropsAnOffCentreGrasp) {
  const GripperModel g = Gripper();
  SimObjectOptions oo;
  oo.mass_kg = 1.0;
  // A long bar gripped near one end: it holds still but pivots out while shaking.
  const SimObject object = MakeSimObject(testing::MakeBox({0.04, 0.40, 0.05}, 4), oo);
  SimOptions so;
  so.force_n = 20;
  so.shake = true;
  const auto centred = Records({TopDown({0, 0, 0.04}, {1, 0, 0}), TopDown({0, 0.17, 0.04}, {1, 0, 0})});
  const auto r = SimulateGrasps(object, centred, g, so, 1, 2);
  EXPECT_TRUE(r[0].success) << r[0].reason;
  EXPECT_FALSE(r[1].success);
  EXPECT_TRUE(r[1].reason == "dropped_while_shaking" || r[1].reason == "slipped") << r[1].reason;
}

// A bar held off its centre twists between the pads once gravity's torque exceeds what the pads'
// torsional friction holds (about 2 x mu x force x pad_torsion_m plus the point contacts' share).
TEST(Sim, TorsionalFrictionOfThePads) {
  const GripperModel g = Gripper();
  SimObjectOptions oo;
  oo.mass_kg = 0.3;
  const SimObject bar = MakeSimObject(testing::MakeBox({0.04, 0.40, 0.05}, 4), oo);
  SimOptions so;
  so.force_n = 20;
  // 0.3 kg at 4 cm: 0.12 N m (holds); at 10 cm: 0.29 N m (twists out).
  const auto r = SimulateGrasps(bar, Records({TopDown({0, 0.04, 0.04}, {1, 0, 0}), TopDown({0, 0.10, 0.04}, {1, 0, 0})}),
                                g, so, 1, 2);
  EXPECT_TRUE(r[0].success) << r[0].reason;
  EXPECT_FALSE(r[1].success);
  so.pad_torsion_m = 0;  // Bullet's point contacts alone hold too little
  EXPECT_FALSE(SimulateGrasps(bar, Records({TopDown({0, 0.04, 0.04}, {1, 0, 0})}), g, so, 1, 1)[0].success);
}

TEST(Sim, MeshesItDidNotMake) {
  // An open box (top face missing): mass from its hull, still graspable.
  TriMesh open = testing::MakeBox({0.05, 0.10, 0.10}, 1);
  TriMesh cut;
  cut.V = open.V;
  std::vector<int> keep;
  for (Eigen::Index f = 0; f < open.num_faces(); ++f) {
    const double zc = (open.V(open.F(f, 0), 2) + open.V(open.F(f, 1), 2) + open.V(open.F(f, 2), 2)) / 3;
    if (zc < 0.0999) keep.push_back(int(f));
  }
  cut.F.resize(keep.size(), 3);
  for (size_t i = 0; i < keep.size(); ++i) cut.F.row(i) = open.F.row(keep[i]);
  const SimObject object = MakeSimObject(cut);
  EXPECT_FALSE(object.watertight_mass);
  EXPECT_NEAR(object.mass.volume_m3, 0.05 * 0.10 * 0.10, 1e-6);
  const auto r = SimulateGrasps(object, Records({TopDown({0, 0, 0.075}, {1, 0, 0})}), Gripper(), SimOptions{}, 0, 1);
  EXPECT_TRUE(r[0].success) << r[0].reason;
  // An inside-out closed mesh is flipped.
  TriMesh inverted = testing::MakeBox({0.05, 0.10, 0.10}, 4);
  inverted.F.col(1).swap(inverted.F.col(2));
  EXPECT_NEAR(MakeSimObject(inverted).mass.volume_m3, 0.0005, 1e-7);
  // A flat mesh has no volume.
  TriMesh flat = testing::MakeBox({0.05, 0.10, 0.10}, 4);
  flat.V.col(2).setZero();
  EXPECT_THROW(MakeSimObject(flat), ValueError);
}

// The command end to end: sim.json in input order; bad input exits 3 with no output.
TEST(Sim, Command) {
  const fs::path dir = fs::path(GF_BINARY_DIR) / "sim_test_cmd";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A box in centimetres, y up: the command converts it.
  TriMesh box_cm = testing::MakeBox({0.05, 0.12, 0.10}, 4);
  Eigen::MatrixX3d V = box_cm.V * 100.0;
  box_cm.V.col(0) = V.col(0);
  box_cm.V.col(1) = V.col(2);   // file y = up
  box_cm.V.col(2) = -V.col(1);
  SaveMesh(dir / "box.ply", box_cm);
  GraspFile gf;
  gf.gripper = "robotiq_2f85";
  gf.object = "box";
  gf.grasps = Records({TopDown({0, 0, 0.075}, {1, 0, 0}), TopDown({0, 0.12, 0.075}, {1, 0, 0})});
  WriteGraspFile(dir / "grasps.json", gf);
  const std::string common = " --quiet --threads 2 --scale 0.01 --up y --mass 0.3";
  int rc = testing::RunGraspforge("sim --mesh " + (dir / "box.ply").string() + " --grasps " +
                                  (dir / "grasps.json").string() + " --out " + (dir / "sim.json").string() + common)
               .code;
  ASSERT_EQ(rc, 0);
  const nlohmann::json j = ReadJsonFile(dir / "sim.json");
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_EQ(j["results"][0]["index"], 0);
  EXPECT_TRUE(j["results"][0]["success"].get<bool>());
  EXPECT_EQ(j["results"][1]["reason"], "nothing_between_pads");
  EXPECT_EQ(j["settings"]["collision"], "convex");
  EXPECT_NEAR(j["settings"]["mass_kg"].get<double>(), 0.3, 1e-9);
  EXPECT_TRUE(fs::exists(dir / "sim.options.yaml"));

  // A pose that is not rigid: exit 3, nothing written.
  nlohmann::json bad = ReadJsonFile(dir / "grasps.json");
  bad["grasps"][0]["T_obj_grasp"][0][0] = 2.0;
  std::ofstream(dir / "bad.json") << bad.dump();
  rc = testing::RunGraspforge("sim --mesh " + (dir / "box.ply").string() + " --grasps " + (dir / "bad.json").string() +
                              " --out " + (dir / "bad_sim.json").string() + common)
           .code;
  EXPECT_EQ(rc, 3);
  EXPECT_FALSE(fs::exists(dir / "bad_sim.json"));
  // A flat mesh: exit 3.
  TriMesh flat = testing::MakeBox({0.05, 0.12, 0.10}, 4);
  flat.V.col(2).setZero();
  SaveMesh(dir / "flat.ply", flat);
  rc = testing::RunGraspforge("sim --mesh " + (dir / "flat.ply").string() + " --grasps " +
                              (dir / "grasps.json").string() + " --out " + (dir / "flat_sim.json").string() + " --quiet")
           .code;
  EXPECT_EQ(rc, 3);
  EXPECT_FALSE(fs::exists(dir / "flat_sim.json"));
}

// validate-labels on a synthetic manifest: consistent labels pass (exit 0); a label whose grasp was
// not moved with its camera (a typical augmentation bug) is found and the command exits 1.
TEST(Sim, ValidateLabels) {
  const fs::path dir = fs::path(GF_BINARY_DIR) / "sim_test_labels";
  fs::remove_all(dir);
  fs::create_directories(dir);
  SaveMesh(dir / "mesh.ply", testing::MakeBox({0.05, 0.12, 0.10}, 4));
  const Eigen::Isometry3d T_obj_grasp = TopDown({0, 0, 0.075}, {1, 0, 0});
  auto write = [&](const fs::path& file, bool with_bug) {
    std::ofstream out(file);
    Rng rng(5);
    for (int i = 0; i < 12; ++i) {
      // A camera 0.6 m away looking at the object from a random direction above the table.
      Eigen::Vector3d eye = rng.UnitVector();
      eye.z() = std::abs(eye.z()) + 0.2;
      const Eigen::Isometry3d T_obj_cam = LookAt(0.6 * eye.normalized(), {0, 0, 0.05}, {0, 0, 1});
      const Eigen::Isometry3d T_cam_obj = T_obj_cam.inverse();
      Eigen::Isometry3d T_cam_grasp = T_cam_obj * T_obj_grasp;
      if (with_bug && i == 7) T_cam_grasp = T_obj_cam.inverse() * Eigen::Translation3d(0, 0.1, 0) * T_obj_grasp;
      nlohmann::json j = {{"id", "s" + std::to_string(i)}, {"object", "box"}, {"T_cam_obj", TransformToJson(T_cam_obj)},
                          {"T_cam_grasp", TransformToJson(T_cam_grasp)}, {"T_obj_grasp", TransformToJson(T_obj_grasp)},
                          {"gripper", "robotiq_2f85"}, {"mesh", "mesh.ply"}};
      out << j.dump() << "\n";
    }
  };
  write(dir / "manifest.jsonl", false);
  write(dir / "buggy.jsonl", true);
  const auto samples = ReadLabelManifest(dir / "buggy.jsonl");
  ASSERT_EQ(samples.size(), 12u);
  std::map<std::string, SimObject> objects{{"box", MakeSimObject(testing::MakeBox({0.05, 0.12, 0.10}, 4))}};
  std::map<std::string, GripperModel> grippers{{"robotiq_2f85", Gripper()}};
  const auto r = ValidateLabels(samples, objects, grippers, ValidateLabelsOptions{}, 0, 2);
  EXPECT_FALSE(r.consistent);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_EQ(r.objects[0].successes, 11u);
  EXPECT_EQ(r.objects[0].trials, 2u);  // identical labels share one trial
  EXPECT_TRUE(r.samples[7].pose_outlier);
  EXPECT_NEAR(r.samples[7].pose_error_m, 0.1, 1e-6);
  EXPECT_EQ(r.samples[7].reason, "nothing_between_pads");

  const std::string validate = "validate-labels --quiet --labels ";
  int rc = testing::RunGraspforge(validate + dir.string() + " --out " + (dir / "report.json").string()).code;
  EXPECT_EQ(rc, 0);
  EXPECT_TRUE(ReadJsonFile(dir / "report.json")["consistent"].get<bool>());
  rc = testing::RunGraspforge(validate + (dir / "buggy.jsonl").string()).code;
  EXPECT_EQ(rc, 1);
  // A manifest line that is not rigid: exit 3.
  std::ofstream(dir / "bad.jsonl") << R"({"id": "x", "object": "box", "T_cam_obj": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "T_cam_grasp": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "mesh": "mesh.ply"})"
                                   << "\n";
  rc = testing::RunGraspforge(validate + (dir / "bad.jsonl").string()).code;
  EXPECT_EQ(rc, 3);
}

}  // namespace
}  // namespace gf

namespace gf {
namespace {

// validate-labels loads its objects' meshes on its threads; the error it reports is the first bad
// object's in the manifest's order, not the first to fail in time: here the second object's mesh is
// missing (fails at once) and the first's is a dense flat mesh (fails only once read).
TEST(Sim, ValidateLabelsNamesTheFirstBadObjectsMeshWhateverTheThreads) {
  const fs::path dir = fs::path(GF_BINARY_DIR) / "sim_test_labels_order";
  fs::remove_all(dir);
  fs::create_directories(dir);
  TriMesh flat = testing::MakeBox({0.05, 0.12, 0.10}, 60);
  flat.V.col(2).setZero();
  SaveMesh(dir / "first.ply", flat);
  std::ofstream out(dir / "manifest.jsonl");
  const Eigen::Isometry3d T = Eigen::Translation3d(0, 0, 0.5) * Eigen::Isometry3d::Identity();
  for (const char* object : {"first", "second"})
    out << nlohmann::json{{"id", object}, {"object", object}, {"T_cam_obj", TransformToJson(T)},
                          {"T_cam_grasp", TransformToJson(T)}, {"mesh", std::string(object) + ".ply"}}
               .dump()
        << "\n";
  out.close();
  for (int run = 0; run < 3; ++run) {
    const testing::CliResult r =
        testing::RunGraspforge("validate-labels --quiet --threads 2 --labels " + dir.string());
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find("first.ply"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("second.ply"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace gf
