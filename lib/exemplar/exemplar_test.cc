// The category rules of exemplar.h on hand-made grasp lists, and `graspforge exemplar` on a bad file.
// The rules on planned grasps of the YCB boxes and the mug: lib/grasps/grasps_test.cc (Plan.*).
#include "exemplar/exemplar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/json_io.h"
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

// With physics results the rule chooses only among the grasps that lifted: a grasp that slipped gives
// labels that slip, however near the target it lies (the shoes' exemplars that slipped in sim.json).
TEST(Exemplar, ChoosesOnlyAmongGraspsThatLifted) {
  auto top_down = [](double x, double eps) {
    GraspRecord r;
    r.T_obj_grasp.linear() << 0, 1, 0, 1, 0, 0, 0, 0, -1;  // z down, closing along +x
    r.T_obj_grasp.translation() = Eigen::Vector3d(x, 0, 0.1);
    r.extra["quality"] = {{"epsilon", eps}, {"robust_epsilon", eps}};
    return r;
  };
  // Two in the target's region (the nearer slipped), one outside it that lifted.
  const std::vector<GraspRecord> g = {top_down(0.0, 0.2), top_down(0.006, 0.1), top_down(0.05, 0.9)};
  ExemplarObject obj;
  obj.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-0.05, -0.05, 0), Eigen::Vector3d(0.05, 0.05, 0.1));
  obj.known = true;
  CategoryRule side;
  side.rule = ExemplarRule::kSidePoint;
  side.targets_m = {0, 0, 0.1};
  side.approaches = {0, 0, -1};
  side.region_m = 0.01;
  EXPECT_EQ(ChooseExemplar(g, side, obj).index, 0u);
  const ExemplarChoice c = ChooseExemplar(g, side, obj, {false, true, true});
  EXPECT_EQ(c.index, 1u);
  EXPECT_TRUE(c.details.at("in_region").get<bool>());
  EXPECT_EQ(c.details.at("physics").at("lifted"), 2);
  EXPECT_EQ(c.details.at("physics").at("dropped_not_lifted"), 1);
  EXPECT_EQ(c.details.at("physics").at("dropped_rule_candidates"), 1);
  // Only the grasp outside the region lifted: the rule takes it (and says it is not in the region).
  const ExemplarChoice outside = ChooseExemplar(g, side, obj, {false, false, true});
  EXPECT_EQ(outside.index, 2u);
  EXPECT_FALSE(outside.details.at("in_region").get<bool>());
  // max_quality and box among the lifted too; fallback likewise.
  EXPECT_EQ(ChooseExemplar(g, LoadCategoryRule("max_quality"), obj, {true, true, false}).index, 0u);
  EXPECT_EQ(ChooseExemplar(g, LoadCategoryRule("box"), obj, {false, true, true}).index, 1u);
  EXPECT_THROW(ChooseExemplar(g, side, obj, {false, false, false}), ValueError);
  EXPECT_THROW(ChooseExemplar(g, side, obj, {true}), ValueError);
}

// `graspforge exemplar --sim`: the choice among the lifted grasps, recorded in exemplar.json; a sim.json
// in which nothing lifted is refused with one line naming it (exit 3) and nothing written.
TEST(Cli, ExemplarReadsPhysics) {
  ASSERT_TRUE(fs::exists(testing::GraspforgeBinary())) << testing::GraspforgeBinary();
  const fs::path dir = testing::TempDir("exemplar_sim");
  std::ofstream(dir / "g.json") << R"({"gripper":"robotiq_2f85","object":"x","grasps":[)"
                                << R"({"T_obj_grasp":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]],"width_m":0.05,"quality":{"robust_epsilon":0.9}},)"
                                << R"({"T_obj_grasp":[[1,0,0,0.1],[0,1,0,0],[0,0,1,0],[0,0,0,1]],"width_m":0.05,"quality":{"robust_epsilon":0.1}}]})";
  auto sim = [&](const char* name, bool a, bool b) {
    std::ofstream(dir / name) << R"({"results":[{"index":0,"success":)" << (a ? "true" : "false")
                              << R"(},{"index":1,"success":)" << (b ? "true" : "false") << "}]}";
  };
  sim("sim.json", false, true);
  sim("none.json", false, false);
  const std::string base = "exemplar --quiet --grasps " + (dir / "g.json").string() + " --category max_quality";
  ASSERT_EQ(testing::RunGraspforge(base + " --out " + (dir / "all.json").string()).code, 0);
  EXPECT_EQ(ReadExemplarFile(dir / "all.json").grasp.T_obj_grasp.translation().x(), 0.0);
  const testing::CliResult r =
      testing::RunGraspforge(base + " --sim " + (dir / "sim.json").string() + " --out " + (dir / "ex.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json ex = ReadJsonFile(dir / "ex.json");
  EXPECT_EQ(ex.at("index"), 1);
  EXPECT_EQ(ex.at("sim_file"), "sim.json");
  EXPECT_EQ(ex.at("figures").at("physics").at("dropped_not_lifted"), 1);
  const testing::CliResult none =
      testing::RunGraspforge(base + " --sim " + (dir / "none.json").string() + " --out " + (dir / "n.json").string());
  testing::ExpectBadInputRefused(none, "none.json", "lifted", dir / "n.json");
  EXPECT_EQ(std::count(none.err.begin(), none.err.end(), '\n'), 1) << none.err;
  // A sim.json of other grasps (another count) is refused too.
  std::ofstream(dir / "other.json") << R"({"results":[{"index":0,"success":true}]})";
  testing::ExpectBadInputRefused(
      testing::RunGraspforge(base + " --sim " + (dir / "other.json").string() + " --out " + (dir / "o.json").string()),
      "other.json", "results", dir / "o.json");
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
