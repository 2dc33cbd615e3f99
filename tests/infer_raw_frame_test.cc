// infer --raw on a raw camera frame: the networks must see the crop labels made of that frame, and the
// proposal must come back in the frame's camera. Through the real binary: labels on a synthetic capture
// (lib/testing's analytic box), then infer on each of a few frames twice, as the label sample and as the
// raw frame, with the committed GPNet fixtures (both contracts).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/json_io.h"
#include "core/transform.h"
#include "io/capture.h"
#include "io/grasp_file.h"
#include "testing/eigen_matchers.h"
#include "testing/exact_box_capture.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

std::string Graspforge(const std::string& args) {
  const testing::CliResult r = testing::RunGraspforge(args);
  EXPECT_EQ(r.code, 0) << args << "\n" << r.out << r.err;
  return r.out;
}

// The synthetic box's capture in dir/box/capture, seen off the optical axis (the crop's view frame is
// then turned from the camera's by 6-8 deg, so that a proposal mapped back through the wrong
// intrinsics, or made on the uncropped frame, lands centimetres away even from a network as insensitive
// to its input as the 2-epoch fixture), and its labels in dir/box/labels made with `label_flags`.
Capture BoxCaptureWithLabels(const fs::path& dir, const std::string& label_flags = "") {
  testing::SyntheticCaptureSpec spec;
  spec.steps = 4;
  spec.look_at_offset_m = Eigen::Vector3d(0, 0.07, 0);
  const fs::path capture_dir = dir / "box/capture";
  testing::WriteSyntheticCapture(capture_dir, spec);
  WriteExemplarFile(dir / "box/exemplar.json", testing::SyntheticBoxExemplar(spec, Eigen::Vector2d(0.003, -0.01)));
  Graspforge("labels --quiet --capture " + capture_dir.string() + " --exemplar " + (dir / "box/exemplar.json").string() +
             " --mesh " + (capture_dir / "truth/mesh.ply").string() + " --out " + (dir / "box/labels").string() +
             label_flags);
  return ReadCapture(capture_dir);
}

Eigen::Isometry3d Proposal(const fs::path& grasp_json) {
  return TransformFromJson(ReadJsonFile(grasp_json).at("proposal").at("T_cam_grasp"));
}

TEST(InferRawFrame, GivesTheProposalOfTheFramesLabelCrop) {
  const fs::path dir = testing::TempDir("infer_raw_frame");
  const std::string d = dir.string() + "/";
  const Capture capture = BoxCaptureWithLabels(dir);
  // Both contracts: absolute (weights/), and relative to the visible median depth (weights_relative/),
  // whose reference the crop's own depth and intrinsics give.
  std::string common;
  for (const char* weights : {"weights", "weights_relative"}) {
    const std::string gpnet = (fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime" / weights / "gpnet.json").string();
    common = " --quiet --gpnet " + gpnet + " --refine none";
    double max_t = 0, max_r = 0, min_uncropped_t = 1e300;
    for (size_t i : {size_t(0), size_t(5), size_t(10)}) {  // one frame of each camera, 3 cameras x 4 steps
      const CaptureFrame& f = capture.frames[i];
      char id[64];
      std::snprintf(id, sizeof id, "box_%s_f%04zu_a00", f.camera.c_str(), i);
      const std::string n = std::string(weights) + std::to_string(i);
      Graspforge("infer" + common + " --labels " + d + "box/labels --sample " + id + " --out " + d + "label" + n + ".json");
      const fs::path intrinsics = dir / ("intrinsics" + n + ".json");
      WriteJsonFile(intrinsics, CameraToJson(capture.camera(f.camera).intrinsics));
      const std::string frame = " --gray " + capture.path_of(f.rgb).string() + " --depth " +
                                capture.path_of(f.depth).string() + " --mask " + capture.path_of(f.mask).string() +
                                " --intrinsics " + intrinsics.string() + " --depth-scale " +
                                std::to_string(capture.depth_scale);
      Graspforge("infer" + common + " --raw" + frame + " --out " + d + "raw" + n + ".json");
      Graspforge("infer" + common + frame + " --out " + d + "uncropped" + n + ".json");

      const Eigen::Isometry3d T_label = Proposal(dir / ("label" + n + ".json"));
      const Eigen::Isometry3d T_raw = Proposal(dir / ("raw" + n + ".json"));
      EXPECT_THAT(T_raw, testing::IsNearTransform(T_label, 0.001, 0.5 * M_PI / 180)) << weights << " " << id;
      max_t = std::max(max_t, (T_raw.translation() - T_label.translation()).norm());
      max_r = std::max(max_r, RotationAngle(T_raw.linear(), T_label.linear()));
      // The frame given as it is (no crop) is another input to the network: a test the crop must pass.
      min_uncropped_t =
          std::min(min_uncropped_t, (Proposal(dir / ("uncropped" + n + ".json")).translation() - T_label.translation()).norm());
    }
    std::printf("%s: raw frame vs its label crop: proposals differ by at most %.3g mm and %.3g deg; the uncropped "
                "frame's by at least %.1f mm\n",
                weights, 1e3 * max_t, max_r * 180 / M_PI, 1e3 * min_uncropped_t);
    EXPECT_GT(min_uncropped_t, 0.01) << weights;
  }

  // --raw is for camera frames; a labels sample is a crop already.
  EXPECT_EQ(testing::RunGraspforge("infer" + common + " --raw --labels " + d + "box/labels --sample box_cam0_f0000_a00 --out " +
                                   d + "x.json").code,
            2);
  EXPECT_FALSE(fs::exists(dir / "x.json"));
}

// Weights whose contract declares the label crop (the training scripts' "crop" key): infer --raw builds
// that crop without --crop-size/--crop-margin; a flag that differs overrides it and says so; recentring
// on top of a relative contract is refused.
TEST(InferRawFrame, TakesTheCropFromTheContract) {
  const fs::path dir = testing::TempDir("infer_raw_contract_crop");
  const std::string d = dir.string() + "/";
  // Labels with a crop other than the defaults (224 px, margin 0.30).
  const Capture capture = BoxCaptureWithLabels(dir, " --set size=160 --set crop_margin=0.6");
  const fs::path fixtures = fs::path(GF_SOURCE_DIR) / "tests/fixtures/runtime";
  for (const char* weights : {"weights", "weights_relative"}) {
    // The committed fixture plus the labels' crop, as train_gpnet.py writes it for these labels.
    auto j = ReadJsonFile(fixtures / weights / "gpnet.json");
    j["onnx"] = (fixtures / weights / "gpnet.onnx").string();
    j["crop"] = {{"size", 160}, {"crop_margin", 0.6}, {"depth_scale", 0.001}, {"depth_discontinuity_m", 0.01}};
    const fs::path declared = dir / (std::string(weights) + "_crop.json");
    WriteJsonFile(declared, j);
    const std::string common = " --quiet --refine none --gpnet ";
    double max_t = 0, max_r = 0, min_default_t = 1e300;
    for (size_t i : {size_t(0), size_t(5), size_t(10)}) {
      const CaptureFrame& f = capture.frames[i];
      char id[64];
      std::snprintf(id, sizeof id, "box_%s_f%04zu_a00", f.camera.c_str(), i);
      const std::string n = std::string(weights) + std::to_string(i);
      Graspforge("infer" + common + declared.string() + " --labels " + d + "box/labels --sample " + id + " --out " + d +
                 "label" + n + ".json");
      const fs::path intrinsics = dir / ("intrinsics" + n + ".json");
      WriteJsonFile(intrinsics, CameraToJson(capture.camera(f.camera).intrinsics));
      const std::string frame = " --raw --gray " + capture.path_of(f.rgb).string() + " --depth " +
                                capture.path_of(f.depth).string() + " --mask " + capture.path_of(f.mask).string() +
                                " --intrinsics " + intrinsics.string() + " --depth-scale " +
                                std::to_string(capture.depth_scale);
      Graspforge("infer" + common + declared.string() + frame + " --out " + d + "raw" + n + ".json");
      // The same network without the key: the labels defaults, not the crop it was trained on.
      Graspforge("infer" + common + (fixtures / weights / "gpnet.json").string() + frame + " --out " + d + "default" +
                 n + ".json");
      const Eigen::Isometry3d T_label = Proposal(dir / ("label" + n + ".json"));
      const Eigen::Isometry3d T_raw = Proposal(dir / ("raw" + n + ".json"));
      EXPECT_THAT(T_raw, testing::IsNearTransform(T_label, 0.001, 0.5 * M_PI / 180)) << weights << " " << id;
      max_t = std::max(max_t, (T_raw.translation() - T_label.translation()).norm());
      max_r = std::max(max_r, RotationAngle(T_raw.linear(), T_label.linear()));
      min_default_t = std::min(min_default_t,
                               (Proposal(dir / ("default" + n + ".json")).translation() - T_label.translation()).norm());
    }
    std::printf("%s with the crop declared: raw frame vs its label crop %.3g mm, %.3g deg; without the key (the "
                "default crop) at least %.2f mm off\n",
                weights, 1e3 * max_t, max_r * 180 / M_PI, 1e3 * min_default_t);
    EXPECT_GT(min_default_t, max_t) << "the declared crop made no difference: the test would not see a wrong crop";

    // A flag that differs from the contract overrides it, and says so on stderr.
    const CaptureFrame& f = capture.frames[0];
    const fs::path intrinsics = dir / (std::string(weights) + "intrinsics0.json");
    WriteJsonFile(intrinsics, CameraToJson(capture.camera(f.camera).intrinsics));
    const testing::CliResult r = testing::RunGraspforge(
        "infer" + common + declared.string() + " --raw --gray " + capture.path_of(f.rgb).string() + " --depth " +
        capture.path_of(f.depth).string() + " --mask " + capture.path_of(f.mask).string() + " --intrinsics " +
        intrinsics.string() + " --depth-scale " + std::to_string(capture.depth_scale) +
        " --crop-size 224 --crop-margin 0.3 --out " + d + "override.json");
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_NE(r.err.find("--crop-size 224 overrides the size 160"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--crop-margin 0.3 overrides the crop_margin 0.6"), std::string::npos) << r.err;
    // ... and gives what the key-less contract gives with the defaults.
    EXPECT_THAT(Proposal(dir / "override.json"),
                testing::IsNearTransform(Proposal(dir / (std::string("default") + weights + "0.json")), 1e-9, 1e-9));
  }

  // infer.gpnet_recentre_depth is for absolute weights: on the relative contract it is a usage error
  // (exit 2, nothing written); on the absolute one it runs.
  const std::string sample = " --labels " + d + "box/labels --sample box_cam0_f0000_a00 --refine none --quiet";
  const testing::CliResult bad = testing::RunGraspforge("infer --gpnet " + (fixtures / "weights_relative/gpnet.json").string() +
                                                        sample + " --set gpnet_recentre_depth=true --out " + d + "bad.json");
  EXPECT_EQ(bad.code, 2) << bad.out << bad.err;
  EXPECT_NE(bad.err.find("depth_reference"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad.json"));
  const testing::CliResult bad_eval = testing::RunGraspforge(
      "evaluate --quiet --labels " + d + "box/labels --gpnet " + (fixtures / "weights_relative/gpnet.json").string() +
      " --set infer.gpnet_recentre_depth=true --set physics=false --out " + d + "bad_eval");
  EXPECT_EQ(bad_eval.code, 2) << bad_eval.out << bad_eval.err;
  EXPECT_NE(bad_eval.err.find("infer.gpnet_recentre_depth"), std::string::npos) << bad_eval.err;
  EXPECT_FALSE(fs::exists(dir / "bad_eval"));
  Graspforge("infer --gpnet " + (fixtures / "weights/gpnet.json").string() + sample +
             " --set gpnet_recentre_depth=true --out " + d + "ok.json");
}

}  // namespace
}  // namespace gf
