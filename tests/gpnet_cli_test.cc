// `graspforge evaluate` with GPNet proposals executed in physics, through the real binary, on the
// committed fixtures (tests/fixtures/runtime): the view-frame GPNet and box_a's labels, its samples
// given the off-centre principal point of a crop, so that the view frame differs from the camera's.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/json_io.h"
#include "core/transform.h"
#include "io/manifest.h"
#include "io/rgbd_image.h"
#include "runtime/runtime.h"
#include "runtime/weights.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

const fs::path kFixtures = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime";

// box_a's manifest rewritten into `dir`: paths absolute, the mesh named (physics needs it), and each
// sample's principal point moved off the image centre, as an augmented crop's is.
fs::path CropLikeManifest(const fs::path& dir) {
  const fs::path src_dir = kFixtures / "labels/box_a/labels";
  const fs::path manifest = dir / "manifest.jsonl";
  std::ofstream out(manifest);
  for (nlohmann::json j : ReadManifest(src_dir / "manifest.jsonl")) {
    for (const char* key : {"gray", "depth", "mask", "srnet_target"})
      if (j.contains(key)) j[key] = (src_dir / j[key].get<std::string>()).string();
    j["mesh"] = (kFixtures / "labels/box_a/mesh.ply").string();
    auto& K = j["intrinsics"];
    K["cx"] = 0.3 * K["width"].get<double>();
    K["cy"] = 0.65 * K["height"].get<double>();
    out << j.dump() << "\n";
  }
  return manifest;
}

// The proposal the view-frame fixture makes for one sample, computed here from the network's raw
// output: T_cam_grasp = R_view_cam^T * T_view_grasp.
Eigen::Isometry3d ExpectedProposal(const OnnxNet& net, const nlohmann::json& sample) {
  const PinholeCamera cam = CameraFromJson(sample.at("intrinsics"));
  const RgbdImage image = LoadRgbdImage(sample.at("gray").get<std::string>(), sample.at("depth").get<std::string>(),
                                        sample.at("mask").get<std::string>(), sample.at("depth_scale").get<double>(), cam);
  Eigen::Isometry3d T_cam_view = Eigen::Isometry3d::Identity();
  T_cam_view.linear() = ViewRotation(cam).transpose();
  return T_cam_view * PoseFromLabel12(net.Run(image), "sample");
}

TEST(EvaluateCli, GpnetViewFrameProposalsAreExecutedInPhysics) {
  const fs::path dir = testing::TempDir("evaluate_gpnet_physics");
  const fs::path manifest = CropLikeManifest(dir);
  const fs::path gpnet = kFixtures / "weights/gpnet.json";
  const OnnxNet net(gpnet);
  ASSERT_EQ(net.contract().output_frame, "view");

  const auto run = testing::RunGraspforge("evaluate --quiet --labels " + manifest.string() + " --gpnet " +
                                          gpnet.string() + " --out " + (dir / "eval").string() +
                                          " --set 'proposals=[gpnet]' --set 'refines=[none]' --split test"
                                          " --max-per-object 2 --threads 2");
  ASSERT_EQ(run.code, 0) << run.out << run.err;
  for (const char* f : {"report.json", "report.md", "table3.png", "evaluate.options.yaml"})
    EXPECT_TRUE(fs::is_regular_file(dir / "eval" / f)) << f;
  const nlohmann::json report = ReadJsonFile(dir / "eval/report.json");
  ASSERT_EQ(report.at("results").size(), 2u);  // 2 test views x gpnet x none
  EXPECT_EQ(report.at("physics").at("trials").get<int>(), 2);
  EXPECT_EQ(report.at("summary").at("gpnet + none").at("physics").at("trials").get<int>(), 2);

  std::map<std::string, nlohmann::json> samples;
  for (const auto& s : ReadManifest(manifest)) samples[s.at("id").get<std::string>()] = s;
  for (const auto& r : report.at("results")) {
    ASSERT_EQ(r.at("proposal"), "gpnet");
    EXPECT_TRUE(r.at("success").is_boolean()) << r.dump();  // executed in physics
    const nlohmann::json& s = samples.at(r.at("id").get<std::string>());
    const Eigen::Isometry3d T_cam_label = TransformFromJson(s.at("T_cam_grasp"));
    const Eigen::Isometry3d T_cam_proposal = ExpectedProposal(net, s);
    const double t_err = (T_cam_proposal.translation() - T_cam_label.translation()).norm();
    // Both sides compute the same doubles from the same float output: measured equal; allowed 1e-9 m.
    EXPECT_NEAR(r.at("t_err_m").get<double>(), t_err, 1e-9) << r.at("id");
    // Read in the camera frame, the same output would be a different grasp (the test can tell).
    const Eigen::Isometry3d T_unmapped = PoseFromLabel12(net.Run(LoadRgbdImage(
        s.at("gray").get<std::string>(), s.at("depth").get<std::string>(), s.at("mask").get<std::string>(),
        s.at("depth_scale").get<double>(), CameraFromJson(s.at("intrinsics")))), "sample");
    EXPECT_GT((T_unmapped.translation() - T_cam_proposal.translation()).norm(), 0.01) << r.at("id");
  }

  // Physics needs each sample's mesh: the committed manifest names none, an input error (exit 3)
  // that leaves no report.
  const auto no_mesh = testing::RunGraspforge("evaluate --quiet --labels " +
                                              (kFixtures / "labels/box_a/labels").string() + " --gpnet " +
                                              gpnet.string() + " --out " + (dir / "eval_nomesh").string() +
                                              " --set 'proposals=[gpnet]' --set 'refines=[none]' --max-per-object 1");
  EXPECT_EQ(no_mesh.code, 3) << no_mesh.out << no_mesh.err;
  EXPECT_FALSE(fs::exists(dir / "eval_nomesh/report.json"));
  // A GPNet proposal without GPNet weights is a usage error (exit 2).
  const auto no_weights = testing::RunGraspforge("evaluate --quiet --labels " + manifest.string() + " --out " +
                                                 (dir / "eval_noweights").string() +
                                                 " --set 'proposals=[gpnet]' --set 'refines=[none]' --max-per-object 1");
  EXPECT_EQ(no_weights.code, 2) << no_weights.out << no_weights.err;
}

}  // namespace
}  // namespace gf
