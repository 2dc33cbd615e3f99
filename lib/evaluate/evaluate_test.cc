// The evaluation matrix: Wilson intervals, and evaluate on a labels set of synthetic views with known
// truth (success rates in physics, Table III's rows and columns, input errors).
#include "evaluate/evaluate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/transform.h"
#include "io/mesh_io.h"
#include "testing/meshes.h"
#include "testing/synthetic_view.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::RenderSyntheticView;
using testing::SyntheticView;

TEST(Evaluate, WilsonIntervals) {
  // Known values (Wilson 1927; z = 1.96): 0/4 -> [0, 0.490], 4/4 -> [0.510, 1], 50/100 -> [0.404, 0.596].
  const Rate none = WilsonRate(0, 4), all = WilsonRate(4, 4), half = WilsonRate(50, 100);
  EXPECT_NEAR(none.lo, 0.0, 1e-12);
  EXPECT_NEAR(none.hi, 0.4899, 1e-3);
  EXPECT_NEAR(all.lo, 0.5101, 1e-3);
  EXPECT_NEAR(all.hi, 1.0, 1e-12);
  EXPECT_NEAR(half.lo, 0.4038, 1e-3);
  EXPECT_NEAR(half.hi, 0.5962, 1e-3);
  EXPECT_EQ(WilsonRate(0, 0).trials, 0);
}

// A small labels set written here: a standing box (6 x 4 x 12 cm) seen from 45 deg at `views`
// turntable angles all around, its exemplar top-down across the 4 cm side.
struct BoxViews {
  fs::path dir;
  Eigen::Isometry3d T_obj_exemplar = Eigen::Isometry3d::Identity();
  TriMesh library;
  InferInputs shared;
};

std::unique_ptr<BoxViews> WriteBoxViews(const std::string& name, int views) {
  auto b = std::make_unique<BoxViews>();
  const fs::path& dir = b->dir = testing::TempDir(name);
  fs::create_directories(dir / "images");
  const Eigen::Vector3d size(0.06, 0.04, 0.12);
  const TriMesh box = testing::MakeBox(size);
  SaveMesh(dir / "mesh.ply", box);
  std::ofstream(dir / "mesh.json") << R"({"mass_kg": 0.3})";
  // Top-down, closing across the 4 cm side: tool z = -z_obj, y = y_obj.
  Eigen::Isometry3d& T_obj_exemplar = b->T_obj_exemplar;
  T_obj_exemplar.linear() << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  T_obj_exemplar.translation() = Eigen::Vector3d(0, 0, size.z() - 0.012);
  const Eigen::MatrixX3d dense = SampleMeshSurface(box, 150000, 3);
  {
    std::ofstream manifest(dir / "manifest.jsonl");
    for (int k = 0; k < views; ++k) {
      const double turntable = 20 + 360.0 / views * k;
      const SyntheticView v = RenderSyntheticView(box, dense, 45, turntable, 0.0005, k);
      const std::string id = "box_" + std::to_string(k);
      cv::imwrite((dir / "images" / (id + "_gray.png")).string(), v.image.gray);
      cv::imwrite((dir / "images" / (id + "_depth.png")).string(), v.image.depth);
      cv::imwrite((dir / "images" / (id + "_mask.png")).string(), v.image.mask);
      const auto& c = v.image.camera;
      nlohmann::json s{{"id", id}, {"object", "box"}, {"split", "test"}, {"turntable_deg", turntable},
                       {"gray", "images/" + id + "_gray.png"}, {"depth", "images/" + id + "_depth.png"},
                       {"mask", "images/" + id + "_mask.png"}, {"depth_scale", v.image.depth_scale},
                       {"intrinsics", {{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}, {"width", c.width}, {"height", c.height}}},
                       {"T_cam_obj", TransformToJson(v.T_cam_obj)}, {"T_cam_grasp", TransformToJson(v.T_cam_obj * T_obj_exemplar)},
                       {"mesh", "mesh.ply"}};
      manifest << s.dump() << "\n";
    }
  }
  b->shared.gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  b->library = LoadMesh(dir / "mesh.ply");
  b->shared.library_mesh = &b->library;
  b->shared.T_obj_exemplar = T_obj_exemplar;
  return b;
}

// Evaluate on the box's views (16 all around): the exemplar executed in physics lifts every time, the
// Naive proposal alone (20 cm above the table) never closes on anything, and snapping it onto the
// visible cloud brings it down onto the box; trials are the same for any thread count.
TEST(Evaluate, PhysicsSuccessRatesOfProposalsAndRefinements) {
  constexpr int kViews = 16;
  const std::unique_ptr<BoxViews> views = WriteBoxViews("evaluate", kViews);
  const fs::path& dir = views->dir;
  const InferInputs& shared = views->shared;
  EvaluateOptions o;
  o.proposals = {"library", "naive"};
  o.refines = {"none", "visible"};
  const EvaluateResult r1 = EvaluateManifest(dir / "manifest.jsonl", shared, o, {}, 1);
  const EvaluateResult r2 = EvaluateManifest(dir / "manifest.jsonl", shared, o, {}, 2, dir / "eval/report.json");
  // Recorded relative to the report (a moved evaluation gives the same bytes), else as given.
  EXPECT_EQ(r2.report["manifest"], "../manifest.jsonl");
  EXPECT_EQ(r2.markdown.rfind("# graspforge evaluate: ../manifest.jsonl\n", 0), 0u) << r2.markdown.substr(0, 80);
  EXPECT_EQ(r1.report["manifest"], (dir / "manifest.jsonl").string());
  const auto& sum = r1.report["summary"];
  auto rate = [&](const std::string& k) { return sum.at(k).at("physics").at("success_rate").get<double>(); };
  EXPECT_EQ(rate("library + none"), 1.0);
  EXPECT_EQ(rate("naive + none"), 0.0);
  EXPECT_EQ(sum.at("naive + none").at("physics").at("failures").value("nothing_between_pads", 0), kViews);
  // 16 views all around (4 before, where 0.75 was 3 of 4): measured 16 of 16; allowed one failure.
  EXPECT_GE(rate("naive + visible"), 15.0 / kViews);
  EXPECT_EQ(sum.at("library + none").at("physics").at("trials").get<int>(), kViews);
  ASSERT_EQ(r1.report["results"].size(), r2.report["results"].size());
  for (size_t i = 0; i < r1.report["results"].size(); ++i)
    EXPECT_EQ(r1.report["results"][i].at("success"), r2.report["results"][i].at("success")) << i;
  EXPECT_NE(r1.markdown.find("grasp success in physics"), std::string::npos);
  // Table III: a row per system in the paper's order, a column per object, the total with its Wilson
  // interval and the failure reasons; the chart beside it.
  EXPECT_NE(r1.markdown.find("## Table III"), std::string::npos);
  EXPECT_NE(r1.markdown.find("| system | box | total | failures |"), std::string::npos) << r1.markdown;
  EXPECT_NE(r1.markdown.find("| Naive + None | 0 [0, 19] | 0 [0, 19] (0/16) | nothing_between_pads 16 |"), std::string::npos)
      << r1.markdown;
  const auto& table = r1.report.at("table3");
  EXPECT_EQ(table.at("objects"), nlohmann::json::array({"box"}));
  std::vector<std::string> systems;
  for (const auto& row : table.at("rows")) systems.push_back(row.at("key"));
  EXPECT_EQ(systems, (std::vector<std::string>{"naive + visible", "library + visible", "library + none", "naive + none"}));
  EXPECT_EQ(table.at("rows")[2].at("system"), "Library + None");  // registered, as on a robot
  EXPECT_EQ(table.at("rows")[2].at("per_object").at("box").at("successes"), 16);
  EXPECT_GT(r1.chart_png.size(), 1000u);
  EXPECT_EQ(r1.chart_png.substr(1, 3), "PNG");
  EXPECT_FALSE(r1.report.contains("pose_table"));
  // The shoe experiments' layout: a column per object pose (turntable angle, rounded), each sample's
  // trial in its pose's column.
  {
    EvaluateOptions op = o;
    op.pose_table = true;
    const EvaluateResult rp = EvaluateManifest(dir / "manifest.jsonl", shared, op, {}, 2);
    const auto& pt = rp.report.at("pose_table");
    std::vector<int> poses;
    for (int k = 0; k < kViews; ++k) poses.push_back(int(std::lround(20 + 360.0 / kViews * k)) % 360);
    std::sort(poses.begin(), poses.end());
    EXPECT_EQ(pt.at("poses_deg").get<std::vector<int>>(), poses);
    EXPECT_NE(rp.markdown.find("| system | 20 deg | 43 deg | 65 deg |"), std::string::npos) << rp.markdown;
    std::map<std::string, int> success_at_43;  // the sample at 42.5 deg, per system
    for (const auto& row : rp.report.at("results"))
      if (row.at("id") == "box_1") success_at_43[row.at("proposal").get<std::string>() + " + " + row.at("refine").get<std::string>()] = row.at("success").get<bool>();
    for (const auto& row : pt.at("rows")) {
      int sum = 0;
      for (const auto& [pose, rate] : row.at("per_pose").items()) {
        EXPECT_EQ(rate.at("trials"), 1) << pose;
        sum += rate.at("successes").get<int>();
      }
      EXPECT_EQ(sum, row.at("total").at("successes").get<int>()) << row.at("key");
      EXPECT_EQ(row.at("per_pose").at("43").at("successes").get<int>(), success_at_43.at(row.at("key"))) << row.at("key");
    }
  }
  // A sample without a mesh is an input error naming the manifest, unless physics is off.
  {
    std::ofstream(dir / "nomesh.jsonl") << [&] {
      std::ifstream in(dir / "manifest.jsonl");
      std::string line;
      std::getline(in, line);
      auto j = nlohmann::json::parse(line);
      j.erase("mesh");
      return j.dump() + "\n";
    }();
    EXPECT_THROW(EvaluateManifest(dir / "nomesh.jsonl", shared, o, {}, 1), InputError);
    o.physics = false;
    EXPECT_NO_THROW(EvaluateManifest(dir / "nomesh.jsonl", shared, o, {}, 1));
  }
  // A corrupt mesh.json beside the mesh is an input error, not a silent fallback to the density.
  std::ofstream(dir / "mesh.json") << "{not json";
  o.physics = true;
  EXPECT_THROW(EvaluateManifest(dir / "manifest.jsonl", shared, o, {}, 1), InputError);
  fs::remove_all(dir);
}

// Every system's trial on a view meets the same physics perturbation (common random numbers): a
// system's outcomes do not change with the systems evaluated beside it. (Trials were drawn by their
// index in the run: adding a system changed every other system's perturbations.)
TEST(Evaluate, TrialsOfOneViewShareTheirPerturbationWhicheverSystemsRun) {
  const std::unique_ptr<BoxViews> views = WriteBoxViews("evaluate_paired", 4);
  const fs::path manifest = views->dir / "manifest.jsonl";
  EvaluateOptions alone;
  alone.proposals = {"library"};
  alone.refines = {"none"};
  alone.infer.library_pose = LibraryPose::kTruth;
  EvaluateOptions beside = alone;
  beside.proposals = {"naive", "library"};
  beside.refines = {"visible", "none", "library"};
  const EvaluateResult a = EvaluateManifest(manifest, views->shared, alone, {}, 1);
  const EvaluateResult b = EvaluateManifest(manifest, views->shared, beside, {}, 2);
  std::map<std::string, nlohmann::json> lifted_a, lifted_b;  // per "id proposal refine"
  for (const auto* r : {&a, &b})
    for (const auto& row : r->report.at("results"))
      (r == &a ? lifted_a : lifted_b)[row.at("id").get<std::string>() + " " + row.at("proposal").get<std::string>() +
                                      " " + row.at("refine").get<std::string>()] = row.at("lifted_m");
  ASSERT_EQ(lifted_a.size(), 4u);
  for (const auto& [k, lifted] : lifted_a) EXPECT_EQ(lifted, lifted_b.at(k)) << k;
  fs::remove_all(views->dir);
}

}  // namespace
}  // namespace gf
