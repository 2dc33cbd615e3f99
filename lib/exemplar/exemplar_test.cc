// The category rules of exemplar.h on hand-made grasp lists, and `graspforge exemplar` on a bad file.
// The rules on planned grasps of the YCB boxes and the mug: lib/grasps/grasps_test.cc (Plan.*).
#include "exemplar/exemplar.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "io/grasp_file.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

TEST(Exemplar, RulesChooseAsDocumented) {
  auto rec = [](Eigen::Vector3d t, Eigen::Vector3d z, Eigen::Vector3d y, double eps) {
    GraspRecord r;
    r.T_obj_grasp.linear().col(2) = z.normalized();
    r.T_obj_grasp.linear().col(1) = y.normalized();
    r.T_obj_grasp.linear().col(0) = y.normalized().cross(z.normalized());
    r.T_obj_grasp.translation() = t;
    r.extra["quality"] = {{"epsilon", eps}, {"robust_epsilon", eps}};
    return r;
  };
  std::vector<GraspRecord> g = {
      rec({0.02, 0, 0.05}, {0, 0, -1}, {1, 0, 0}, 0.5),    // top-down, off axis
      rec({0.001, 0.002, 0.05}, {0, 0, -1}, {1, 0, 0}, 0.1),  // top-down on axis, across x
      rec({0, 0, 0.05}, {0, 0, -1}, {0, 1, 0}, 0.9),       // on axis but across the wide side
      rec({0.05, 0, 0.03}, {-1, 0, 0}, {0, 1, 0}, 0.7),    // from the side
  };
  ExemplarObject obj;
  obj.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-0.03, -0.05, 0), Eigen::Vector3d(0.03, 0.05, 0.1));
  obj.known = true;
  EXPECT_EQ(ChooseExemplar(g, LoadCategoryRule("box"), obj).index, 1u);
  EXPECT_EQ(ChooseExemplar(g, LoadCategoryRule("max_quality"), obj).index, 2u);
  CategoryRule side;
  side.rule = ExemplarRule::kSidePoint;
  side.targets_m = {0.05, 0, 0.03};
  side.approaches = {-1, 0, 0};
  EXPECT_EQ(ChooseExemplar(g, side, obj).index, 3u);
  EXPECT_THROW(ChooseExemplar(g, LoadCategoryRule("box"), ExemplarObject{}), UsageError);
  // No top-down grasp: an error, or the fallback when the file names one.
  std::vector<GraspRecord> only_side = {g[3]};
  EXPECT_THROW(ChooseExemplar(only_side, LoadCategoryRule("box"), obj), WorkError);
  for (const char* name : {"box", "shoe", "mug"}) EXPECT_NO_THROW(LoadCategoryRule(name)) << name;
  EXPECT_THROW(LoadCategoryRule("no_such_category"), UsageError);
}

TEST(Cli, NonRigidGraspFileExitsThree) {
  // exemplar_test depends on the graspforge target (lib/exemplar/CMakeLists.txt): a missing binary is a failure.
  ASSERT_TRUE(fs::exists(testing::GraspforgeBinary())) << testing::GraspforgeBinary();
  const fs::path dir = testing::TempDir("exemplar_cli");
  std::ofstream(dir / "bad.json") << R"({"gripper":"robotiq_2f85","object":"x","grasps":[{"T_obj_grasp":)"
                                  << R"([[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],"width_m":0.05}]})";
  const int rc = testing::RunGraspforge("exemplar --grasps " + (dir / "bad.json").string() +
                                        " --category max_quality --out " + (dir / "ex.json").string())
                     .code;
  EXPECT_EQ(rc, 3);
  EXPECT_FALSE(fs::exists(dir / "ex.json"));
}

}  // namespace
}  // namespace gf
