// The command contract (DESIGN.md): --help everywhere, exit 2 for a bad command line.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "core/json_io.h"
#include "core/transform.h"
#include "io/mesh_io.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int code;
  std::string out;  ///< stdout, then stderr
};

RunResult Graspforge(const std::string& args) {
  const gf::testing::CliResult r = gf::testing::RunGraspforge(args);
  return {r.code, r.out + r.err};
}

}  // namespace

TEST(Cli, HelpListsSubcommandsAndEachHasHelp) {
  const RunResult help = Graspforge("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("bench"), std::string::npos);
  // Every listed subcommand answers --help with exit 0.
  const auto start = help.out.find("Subcommands:");
  ASSERT_NE(start, std::string::npos);
  std::istringstream lines(help.out.substr(start));
  std::string line;
  std::getline(lines, line);
  std::set<std::string> listed;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (!(words >> name)) continue;
    listed.insert(name);
    const RunResult sub = Graspforge(name + " --help");
    EXPECT_EQ(sub.code, 0) << name;
    EXPECT_NE(sub.out.find("Usage"), std::string::npos) << name;
  }
  // Exactly the commands this build registers (tools/CMakeLists.txt: bench + every cmd_<name>.cc).
  std::set<std::string> expected;
  std::istringstream names(GF_EXPECTED_COMMANDS);
  for (std::string name; names >> name;) expected.insert(name);
  ASSERT_GE(expected.size(), 2u);
  EXPECT_EQ(listed, expected);
}

TEST(Cli, BadCommandLineExitsTwo) {
  EXPECT_EQ(Graspforge("no-such-command").code, 2);
  EXPECT_EQ(Graspforge("").code, 2);
  EXPECT_EQ(Graspforge("bench --no-such-flag").code, 2);
  EXPECT_EQ(Graspforge("bench no-such-benchmark").code, 2);
}

// `bench --quick` runs the named benchmarks at small sizes and exits 0 with their figures; it states
// that targets are not judged (they are stated for the full sizes, where a miss exits 1).
TEST(Cli, BenchQuickRunsAndDoesNotJudgeTargets) {
  const fs::path dir = gf::testing::TempDir("cli_bench");
  const RunResult r = Graspforge("bench --quick --threads 2 --work " + dir.string() + " render labels");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("render: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("labels: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bench --quick: 2 benchmark(s) ran at small sizes"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("missed a target"), std::string::npos) << r.out;
}

// grasps and exemplar through the binary: outputs on success, exit 1 for work that cannot be done
// (an object wider than the stroke everywhere), exit 3 for a missing input; no output on failure.
TEST(Cli, GraspsThenExemplarAndTheirExitCodes) {
  const fs::path dir = gf::testing::TempDir("cli_grasps");
  gf::SaveMesh(dir / "box.ply", gf::testing::MakeBox({0.028, 0.085, 0.073}, 4));  // the gelatin box
  gf::SaveMesh(dir / "big.ply", gf::testing::MakeBox({0.4, 0.4, 0.4}));
  const std::string d = dir.string() + "/";
  const RunResult g = Graspforge("grasps --quiet --mesh " + d + "box.ply --object box --count 5 --out " + d + "g.json");
  ASSERT_EQ(g.code, 0) << g.out;
  EXPECT_TRUE(fs::is_regular_file(dir / "grasps.options.yaml"));
  const nlohmann::json grasps = gf::ReadJsonFile(dir / "g.json");
  ASSERT_EQ(grasps.at("grasps").size(), 5u);
  for (const auto& gr : grasps["grasps"]) {
    const Eigen::Isometry3d T = gf::TransformFromJson(gr.at("T_obj_grasp"));
    EXPECT_LT((T.linear() * T.linear().transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_GT(gr.at("width_m").get<double>(), 0.0);
    EXPECT_LE(gr.at("width_m").get<double>(), 0.085);  // the Robotiq 2F-85 stroke
  }
  const RunResult e = Graspforge("exemplar --quiet --grasps " + d + "g.json --category box --mesh " + d +
                                 "box.ply --out " + d + "ex.json");
  ASSERT_EQ(e.code, 0) << e.out;
  const nlohmann::json ex = gf::ReadJsonFile(dir / "ex.json");
  EXPECT_EQ(ex.at("category"), "box");
  // The exemplar is one of the planned grasps.
  const Eigen::Isometry3d T_ex = gf::TransformFromJson(ex.at("grasp").at("T_obj_grasp"));
  bool found = false;
  for (const auto& gr : grasps["grasps"])
    found |= (gf::TransformFromJson(gr["T_obj_grasp"]).matrix() - T_ex.matrix()).cwiseAbs().maxCoeff() < 1e-9;
  EXPECT_TRUE(found);

  const RunResult wide = Graspforge("grasps --quiet --mesh " + d + "big.ply --object big --count 5 --out " + d + "b.json");
  EXPECT_EQ(wide.code, 1) << wide.out;
  EXPECT_NE(wide.out.find("stroke"), std::string::npos) << wide.out;
  EXPECT_FALSE(fs::exists(dir / "b.json"));
  EXPECT_EQ(Graspforge("grasps --quiet --mesh " + d + "none.ply --object x --out " + d + "n.json").code, 3);
  EXPECT_EQ(Graspforge("exemplar --quiet --grasps " + d + "none.json --category box --out " + d + "n.json").code, 3);
  EXPECT_FALSE(fs::exists(dir / "n.json"));
}

// infer and evaluate with the committed GPNet fixture on the committed labels: the files they write,
// one error for one grasp in both, and their exit codes.
TEST(Cli, InferAndEvaluateWithGpnetWriteTheirReports) {
  const fs::path fixtures = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime";
  const std::string labels = (fixtures / "labels/box_a/labels").string();
  const std::string gpnet = (fixtures / "weights/gpnet.json").string();
  const fs::path dir = gf::testing::TempDir("cli_infer");
  const std::string d = dir.string() + "/";
  const std::string sample = " --labels " + labels + " --sample box_a/cam0_000";
  const RunResult inf = Graspforge("infer --quiet" + sample + " --gpnet " + gpnet + " --refine none --out " + d + "g.json");
  ASSERT_EQ(inf.code, 0) << inf.out;
  const nlohmann::json grasp = gf::ReadJsonFile(dir / "g.json");
  const Eigen::Isometry3d T = gf::TransformFromJson(grasp.at("T_cam_grasp"));
  EXPECT_GT(T.translation().z(), 0.1);  // in front of the camera
  const double infer_t_err = grasp.at("error_vs_label").at("proposal").at("t_m").get<double>();

  const RunResult ev = Graspforge("evaluate --quiet --labels " + labels + " --gpnet " + gpnet + " --out " + d +
                                  "eval --set 'proposals=[gpnet,naive]' --set 'refines=[none]' --set physics=false "
                                  "--split train --max-samples 3");
  ASSERT_EQ(ev.code, 0) << ev.out;
  for (const char* f : {"report.json", "report.md", "evaluate.options.yaml"})
    EXPECT_TRUE(fs::is_regular_file(dir / "eval" / f)) << f;
  const nlohmann::json report = gf::ReadJsonFile(dir / "eval/report.json");
  ASSERT_EQ(report.at("results").size(), 6u);  // 3 samples x 2 proposals x 1 refinement
  EXPECT_TRUE(report.at("summary").contains("gpnet + none"));
  EXPECT_TRUE(report.at("summary").contains("naive + none"));
  bool compared = false;
  for (const auto& r : report["results"]) {
    if (r.at("id") != "box_a/cam0_000" || r.at("proposal") != "gpnet") continue;
    EXPECT_NEAR(r.at("t_err_m").get<double>(), infer_t_err, 1e-9);  // the same grasp, the same error
    compared = true;
  }
  EXPECT_TRUE(compared);

  EXPECT_EQ(Graspforge("infer --quiet" + sample + " --refine none --out " + d + "x.json").code, 2);  // no --gpnet
  EXPECT_EQ(Graspforge("infer --quiet --labels " + labels + " --sample nope --gpnet " + gpnet +
                       " --refine none --out " + d + "x.json").code, 3);
  EXPECT_FALSE(fs::exists(dir / "x.json"));
  EXPECT_EQ(Graspforge("evaluate --quiet --labels " + d + "nowhere --out " + d + "eval2").code, 3);
  EXPECT_FALSE(fs::exists(dir / "eval2/report.json"));
}
