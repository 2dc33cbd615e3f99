// docs/weights.md quotes what `--tiny` training reaches on the demo dataset, and what the C++ runtime
// then measures with those weights. CTest's `tiny_documented_figures` (after `demo_dataset` and
// `train_tiny`) sets GF_TINY_DOCUMENTED_WEIGHTS (the freshly trained weights) and GF_DEMO_MANIFEST and
// holds both to the document's own sentences, parsed here so that the two cannot drift apart. Without
// those variables (a plain run of this binary) the tests skip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "core/json_io.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

const std::string kNum = "([0-9][0-9,]*(?:\\.[0-9]+)?)";

// The numbers of the first match of `pattern` in docs/weights.md (whitespace runs read as one space,
// thousands separators dropped); a sentence no longer there fails the test.
std::vector<double> Quoted(const std::string& pattern, size_t count) {
  std::ifstream file(fs::path(GF_SOURCE_DIR) / "docs/weights.md");
  std::stringstream buffer;
  buffer << file.rdbuf();
  const std::string doc = std::regex_replace(buffer.str(), std::regex(R"(\s+)"), " ");
  std::smatch m;
  if (!std::regex_search(doc, m, std::regex(pattern)) || m.size() != count + 1) {
    ADD_FAILURE() << "docs/weights.md no longer says: " << pattern;
    return std::vector<double>(count, std::nan(""));
  }
  std::vector<double> v;
  for (size_t i = 1; i < m.size(); ++i) v.push_back(std::stod(std::regex_replace(m[i].str(), std::regex(","), "")));
  return v;
}

const char* Env(const char* name) { return std::getenv(name); }

double Mm(const nlohmann::json& metres) { return metres.get<double>() * 1e3; }
double Mm2(const nlohmann::json& square_metres) { return square_metres.get<double>() * 1e6; }

// Measured: equal to the quoted digits on two runs (seeded, one torch thread). Margins: about the
// spread across training seeds for what training decides (seed 2: 17.6 mm against 19.0), the quoted
// rounding for what only the data decides (Naive, the constant rotation, the sphere).
TEST(DocumentedFigures, TinyTrainingOnTheDemoDataset) {
  if (!Env("GF_TINY_DOCUMENTED_WEIGHTS")) GTEST_SKIP() << "run by CTest's tiny_documented_figures";
  const auto gp = Quoted("GPNet median translation error " + kNum + " mm vs the Naive proposal's " + kNum +
                             " mm \\([^)]*\\), rotation " + kNum + "°; val \\(unseen views of the training boxes\\) " +
                             kNum + " mm vs Naive " + kNum + " mm",
                         5);
  const auto constant = Quoted("best constant rotation \\(the training labels' mean[^;]*; " + kNum + "° on the sugar box", 1);
  const auto sr = Quoted("SRNet median Chamfer " + kNum + " mm² vs " + kNum + " mm² for a sphere [^(]*\\(val " + kNum +
                             " vs " + kNum + " mm²\\)",
                         4);
  const fs::path dir = Env("GF_TINY_DOCUMENTED_WEIGHTS");
  const nlohmann::json g = ReadJsonFile(dir / "gpnet.json").at("training").at("final");
  const nlohmann::json r = ReadJsonFile(dir / "srnet.json").at("training").at("final");
  EXPECT_NEAR(Mm(g.at("test_median_t_err_m")), gp[0], 1.5);  // held-out sugar box
  EXPECT_NEAR(Mm(g.at("naive_median_t_err_m")), gp[1], 1.0);
  EXPECT_NEAR(g.at("test_median_r_err_deg").get<double>(), gp[2], 3.0);
  EXPECT_NEAR(Mm(g.at("val_median_t_err_m")), gp[3], 1.5);
  EXPECT_NEAR(Mm(g.at("val_naive_median_t_err_m")), gp[4], 1.0);
  EXPECT_NEAR(g.at("const_median_r_err_deg").get<double>(), constant[0], 0.1);
  EXPECT_NEAR(Mm2(r.at("test_median_chamfer_m2")), sr[0], 0.1 * sr[0]);
  EXPECT_NEAR(Mm2(r.at("sphere_median_chamfer_m2")), sr[1], 10.0);
  EXPECT_NEAR(Mm2(r.at("val_median_chamfer_m2")), sr[2], 0.1 * sr[2]);
  EXPECT_NEAR(Mm2(r.at("val_sphere_median_chamfer_m2")), sr[3], 5.0);
}

// `graspforge evaluate` with the trained GPNet on every test view of the demo dataset, in physics.
// Measured: 19.0 mm (Python 19.006) and 69.5% of 1,080 trials, 15 s of CPU. Margins: 0.1 mm against
// Python's own figure (the same network on the same views: only float rounding), 5 points of success
// rate (the binomial spread at 1,080 trials is 1.4 points).
TEST(DocumentedFigures, TinyGpnetInEvaluateOnTheDemoTestSplit) {
  if (!Env("GF_TINY_DOCUMENTED_WEIGHTS") || !Env("GF_DEMO_MANIFEST")) GTEST_SKIP() << "run by CTest's tiny_documented_figures";
  const auto cpp = Quoted("The C\\+\\+ runtime gives the same " + kNum + " mm on the " + kNum +
                              " test views \\(`graspforge evaluate`\\), and these grasps lift the sugar box in " + kNum +
                              "% of the physics trials",
                          3);
  const fs::path weights = Env("GF_TINY_DOCUMENTED_WEIGHTS");
  const fs::path out = testing::TempDir("documented_evaluate");
  const auto run = testing::RunGraspforge("evaluate --quiet --labels " + std::string(Env("GF_DEMO_MANIFEST")) +
                                          " --gpnet " + (weights / "gpnet.json").string() + " --out " + out.string() +
                                          " --set 'proposals=[gpnet]' --set 'refines=[none]' --split test --threads 2");
  ASSERT_EQ(run.code, 0) << run.out << run.err;
  const nlohmann::json report = ReadJsonFile(out / "report.json");
  const nlohmann::json& s = report.at("summary").at("gpnet + none");
  const double python_mm = Mm(ReadJsonFile(weights / "gpnet.json").at("training").at("final").at("test_median_t_err_m"));
  EXPECT_NEAR(Mm(s.at("median_t_err_m")), python_mm, 0.1);
  EXPECT_NEAR(Mm(s.at("median_t_err_m")), cpp[0], 1.5);
  EXPECT_EQ(double(report.at("results").size()), cpp[1]);
  EXPECT_EQ(double(s.at("physics").at("trials").get<int>()), cpp[1]);
  EXPECT_NEAR(100 * s.at("physics").at("success_rate").get<double>(), cpp[2], 5.0);
}

}  // namespace
}  // namespace gf
