// BigBIRD import on the project's own renders (issue 14's test): render a box on a BigBIRD-like rig
// twice (depth cameras 640x480; RGB cameras 1280x1024 2 deg further round the axis, so a different
// camera), write them in BigBIRD's layout (scripts/write_bigbird_layout.py: h5py, PIL), import, and
// compare with the render: poses, depth, masks, and the fused cloud against the true mesh.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/json_io.h"
#include "core/transform.h"
#include "interop/bigbird.h"
#include "io/capture.h"
#include "io/cloud_io.h"
#include "render/render.h"
#include "testing/bigbird_folder.h"
#include "testing/eigen_matchers.h"
#include "testing/meshes.h"
#include "testing/reconstruction_accuracy.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using gf::testing::RunShell;
using Shell = gf::testing::CliResult;

Shell Graspforge(const std::string& args) {
  const testing::CliResult r = testing::RunGraspforge(args);
  return {r.code, r.out + r.err};
}

// The board frame of the written pose files in the render's object frame (write_bigbird_layout.py's
// default --board 0.03,-0.02,20): the imported capture's object frame.
Eigen::Isometry3d BoardFromObject() {
  Eigen::Isometry3d T = RotZ(20 * M_PI / 180);
  T.translation() = Eigen::Vector3d(0.03, -0.02, 0);
  return T;
}

struct Fixture {
  fs::path dir, depth_capture, rgb_capture, bigbird;
  TriMesh mesh;
  Fixture() {
    dir = testing::TempRoot() / "bigbird";
    fs::create_directories(dir);
    mesh = testing::MakeBox({0.06, 0.09, 0.14}, 4);
    Rig rig = LoadRig(FindRigFile("bigbird_5x_carmine"));
    rig.elevations_deg = {26, 67};
    rig.azimuths_deg = {0, 0};
    rig.steps = 12;
    rig.turntable_step_deg = 30;
    RenderOptions ro;
    ro.noise = false;
    ro.object = "box";
    const testing::BigbirdFolder written = testing::WriteBigbirdFolder(mesh, rig, ro, dir, "box_berkeley_rgbd");
    EXPECT_EQ(written.writer.code, 0) << written.writer.out << written.writer.err;
    depth_capture = written.depth_capture;
    rgb_capture = written.rgb_capture;
    bigbird = written.folder;
  }
};
const Fixture& F() {
  static const Fixture f;
  return f;
}

double IoU(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni ? double(inter) / uni : 1.0;
}

// Poses, depth and masks of the imported capture against the render (the filter off, so that every
// reading is compared).
TEST(ImportBigbird, PosesDepthAndMasksMatchTheRender) {
  const Fixture& f = F();
  const fs::path out = f.dir / "imported";
  const Shell r = Graspforge("import bigbird --in " + f.bigbird.string() + " --out " + out.string() +
                             " --discontinuity-raw 0 --threads 2");
  ASSERT_EQ(r.code, 0) << r.out;
  std::printf("%s", r.out.c_str());
  const Capture imp = ReadCapture(out), orig = ReadCapture(f.depth_capture);
  ASSERT_EQ(imp.frames.size(), orig.frames.size());
  const Eigen::Isometry3d T_board_obj = BoardFromObject();
  const std::vector<std::string> sensor{"NP1", "NP5"};
  double worst_t = 0, worst_r = 0, worst_depth = 0, min_iou = 1, sum_iou = 0;
  size_t compared = 0;
  const auto truth_masks = orig.extra.at("truth").at("masks");
  for (size_t k = 0; k < orig.frames.size(); ++k) {
    const CaptureFrame& o = orig.frames[k];
    const int cam_index = o.camera == "cam0" ? 0 : 1;
    const std::string name = sensor[cam_index] + "_" + std::to_string(int(std::lround(o.turntable_deg)));
    const CaptureFrame* i = nullptr;
    for (const auto& fr : imp.frames)
      if (fr.depth == "depth/" + name + ".png") i = &fr;
    ASSERT_NE(i, nullptr) << name;
    // The pose: the render's T_cam_obj with the object frame moved to the board.
    const Eigen::Isometry3d T_true = orig.T_cam_obj(o) * T_board_obj.inverse();
    const Eigen::Isometry3d T_imp = imp.T_cam_obj(*i);
    worst_t = std::max(worst_t, (T_true.translation() - T_imp.translation()).norm());
    worst_r = std::max(worst_r, RotationAngle(T_true.linear(), T_imp.linear()) * 180 / M_PI);
    // Depth: the same readings, in metres by the official formula (NPi_ir_depth_scale 0.97 and 1.03).
    const PinholeCamera& cam = orig.camera(o.camera).intrinsics;
    const cv::Mat d_orig = ReadDepthImage(orig.path_of(o.depth), cam);
    const cv::Mat d_imp = ReadDepthImage(imp.path_of(i->depth), imp.camera(i->camera).intrinsics);
    for (int v = 0; v < d_orig.rows; ++v)
      for (int u = 0; u < d_orig.cols; ++u) {
        const double zo = d_orig.at<uint16_t>(v, u) * orig.depth_scale, zi = d_imp.at<uint16_t>(v, u) * imp.depth_scale;
        ASSERT_EQ(zo > 0, zi > 0) << name << " " << u << "," << v;
        worst_depth = std::max(worst_depth, std::abs(zo - zi));
      }
    // The mask: the RGB camera's mask brought into the depth camera vs the depth camera's true mask.
    const cv::Mat m_true = ReadMaskImage(orig.path_of(truth_masks[k].get<std::string>()), cam);
    const cv::Mat m_imp = ReadMaskImage(imp.path_of(i->mask), cam);
    const double iou = IoU(m_true > 127, m_imp > 127);
    min_iou = std::min(min_iou, iou);
    sum_iou += iou;
    ++compared;
  }
  std::printf("bigbird import vs render (%zu frames): pose %.4f mm / %.4f deg, depth %.3f mm, mask IoU mean %.4f min %.4f\n",
              compared, 1e3 * worst_t, worst_r, 1e3 * worst_depth, sum_iou / compared, min_iou);
  EXPECT_LT(worst_t, 1e-4);
  EXPECT_LT(worst_r, 0.01);
  EXPECT_LE(worst_depth, 0.0006);  // the render's 1 mm unit, written in 0.1 mm x 0.97 / 1.03 raw units
  EXPECT_GE(min_iou, 0.98);  // measured 0.989 (mean 0.994); without the fill of pixels lacking depth 0.806
}

// The colour from the RGB JPEG decoded at half size (the default --rgb-decode-scale 2) against the full
// decode: both against the render's own colour image of the depth camera, on the object pixels both
// masks share. The half-size decode must be as close to it (it is the lossy choice of docs/formats.md).
TEST(ImportBigbird, HalfSizeColourDecodeIsAsCloseAsTheFull) {
  const Fixture& f = F();
  const Capture orig = ReadCapture(f.depth_capture);
  const auto truth_masks = orig.extra.at("truth").at("masks");
  const std::vector<std::string> sensor{"NP1", "NP5"};
  std::map<int, double> error;  // mean |difference| per channel (grey levels) by decode scale
  for (int scale : {1, 2}) {
    const fs::path out = f.dir / ("imported_rgb" + std::to_string(scale));
    const Shell r = Graspforge("import bigbird --in " + f.bigbird.string() + " --out " + out.string() +
                               " --rgb-decode-scale " + std::to_string(scale) + " --threads 2");
    ASSERT_EQ(r.code, 0) << r.out;
    const Capture imp = ReadCapture(out);
    double sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < orig.frames.size(); ++k) {
      const CaptureFrame& o = orig.frames[k];
      const std::string name = sensor[o.camera == "cam0" ? 0 : 1] + "_" + std::to_string(int(std::lround(o.turntable_deg)));
      const cv::Mat c_true = cv::imread(orig.path_of(o.rgb).string(), cv::IMREAD_COLOR);
      const cv::Mat c_imp = cv::imread((out / "rgb" / (name + ".png")).string(), cv::IMREAD_COLOR);
      const cv::Mat m_true = cv::imread(orig.path_of(truth_masks[k].get<std::string>()).string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat m_imp = cv::imread((out / "mask" / (name + ".png")).string(), cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(c_true.empty() || c_imp.empty() || m_true.empty() || m_imp.empty()) << name;
      for (int v = 0; v < c_true.rows; ++v)
        for (int u = 0; u < c_true.cols; ++u) {
          if (m_true.at<uint8_t>(v, u) < 128 || m_imp.at<uint8_t>(v, u) < 128) continue;
          const cv::Vec3b a = c_true.at<cv::Vec3b>(v, u), b = c_imp.at<cv::Vec3b>(v, u);
          for (int ch = 0; ch < 3; ++ch) sum += std::abs(int(a[ch]) - int(b[ch]));
          n += 3;
        }
    }
    ASSERT_GT(n, 0u);
    error[scale] = sum / n;
  }
  std::printf("bigbird colour vs the render's depth-camera colour: mean |difference| %.2f grey levels with the full "
              "decode, %.2f with the half-size decode\n",
              error[1], error[2]);
  EXPECT_LE(error[2], error[1] + 0.5);
}

// segment -> fuse on the imported capture and on the render; the clouds score alike against the true
// mesh (the issue: median within 0.2 mm of the original's; coverage within 10%).
TEST(ImportBigbird, FusedCloudAsGoodAsTheRendersOwn) {
  const Fixture& f = F();
  const fs::path imp = f.dir / "imported_filtered", orig = f.dir / "orig_copy";
  const Shell r = Graspforge("import bigbird --quiet --in " + f.bigbird.string() + " --out " + imp.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::printf("%s", r.out.c_str());
  fs::remove_all(orig);
  fs::copy(f.depth_capture, orig, fs::copy_options::recursive);
  for (const fs::path& c : {imp, orig}) {
    const Shell s = Graspforge("segment --quiet --capture " + c.string());
    ASSERT_EQ(s.code, 0) << s.out;
    const Shell u = Graspforge("fuse --quiet --capture " + c.string() + " --out " + (c / "cloud.ply").string());
    ASSERT_EQ(u.code, 0) << u.out;
  }
  TriMesh truth_board = f.mesh;
  truth_board.Transform(BoardFromObject());
  const testing::CloudScores so = testing::ScoreCloud(ReadCloud(orig / "cloud.ply"), f.mesh, 2);
  const testing::CloudScores si = testing::ScoreCloud(ReadCloud(imp / "cloud.ply"), truth_board, 2);
  std::printf("fused cloud vs truth: render median %.3f mm p95 %.3f mm coverage %.3f; imported median %.3f mm p95 "
              "%.3f mm coverage %.3f\n",
              1e3 * so.median_m, 1e3 * so.p95_m, so.coverage, 1e3 * si.median_m, 1e3 * si.p95_m, si.coverage);
  EXPECT_LE(si.median_m, so.median_m + 0.0002);
  EXPECT_GE(si.coverage, 0.9 * so.coverage);
}

// --cameras and --angles import exactly the frames asked for, with the poses of the full import (the axis
// is fitted to every pose file either way); a sensor or angle the folder lacks is an error naming its file.
TEST(ImportBigbird, CamerasAndAnglesSelectSubsets) {
  const Fixture& f = F();
  const fs::path all = f.dir / "subset_all", sub = f.dir / "subset";
  Shell r = Graspforge("import bigbird --quiet --in " + f.bigbird.string() + " --out " + all.string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = Graspforge("import bigbird --quiet --in " + f.bigbird.string() + " --out " + sub.string() +
                 " --cameras NP5 --angles 300,0,90");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("3 frames (NP5 x 3 angles)"), std::string::npos) << r.out;
  const Capture c_all = ReadCapture(all), c_sub = ReadCapture(sub);
  ASSERT_EQ(c_sub.cameras.size(), 1u);
  EXPECT_EQ(c_sub.cameras[0].id, "NP5");
  std::vector<std::string> depths;
  for (const CaptureFrame& fr : c_sub.frames) {
    depths.push_back(fr.depth);
    const CaptureFrame* same = nullptr;
    for (const CaptureFrame& g : c_all.frames)
      if (g.depth == fr.depth) same = &g;
    ASSERT_NE(same, nullptr) << fr.depth;
    EXPECT_THAT(c_sub.T_cam_obj(fr), testing::IsNearTransform(c_all.T_cam_obj(*same), 1e-12, 1e-10)) << fr.depth;
    EXPECT_EQ(testing::FileBytes(c_sub.path_of(fr.depth)), testing::FileBytes(c_all.path_of(same->depth)));
    EXPECT_EQ(testing::FileBytes(c_sub.path_of(fr.mask)), testing::FileBytes(c_all.path_of(same->mask)));
  }
  std::sort(depths.begin(), depths.end());
  EXPECT_EQ(depths, (std::vector<std::string>{"depth/NP5_0.png", "depth/NP5_300.png", "depth/NP5_90.png"}));

  struct Bad {
    std::string flags, named;
    int code;
  };
  for (const Bad& b : {Bad{"--cameras NP3", "NP3_0.h5", 3}, Bad{"--angles 45", "NP5_45_pose.h5", 3},
                       Bad{"--cameras NP7", "NP1..NP5", 2}, Bad{"--angles 0,0", "repeat", 2}}) {
    const fs::path out = f.dir / "subset_bad";
    r = Graspforge("import bigbird --quiet --in " + f.bigbird.string() + " --out " + out.string() + " " + b.flags);
    EXPECT_EQ(r.code, b.code) << b.flags << ": " << r.out;
    EXPECT_NE(r.out.find(b.named), std::string::npos) << b.flags << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << b.flags;
  }
}

TEST(ImportBigbird, BadInputExitsThreeNamingFileAndKeyAndWritesNothing) {
  const Fixture& f = F();
  auto broken = [&](const std::string& name) {
    const fs::path d = f.dir / ("bad_" + name);
    fs::remove_all(d);
    fs::copy(f.bigbird, d, fs::copy_options::recursive);
    return d;
  };
  struct Case {
    fs::path in;
    std::string named, key;
  };
  std::vector<Case> cases;
  {
    const fs::path d = broken("gap");
    fs::remove(d / "poses/NP5_90_pose.h5");
    cases.push_back({d, "NP5_90_pose.h5", "gap"});
  }
  {
    const fs::path d = broken("key");
    RunShell(std::string(GF_SYSTEM_PYTHON3) + " -c \"import h5py; f = h5py.File('" + (d / "calibration.h5").string() +
             "', 'a'); del f['H_NP1_ir_from_NP5']\"");
    cases.push_back({d, "calibration.h5", "H_NP1_ir_from_NP5"});
  }
  {
    const fs::path d = broken("dtype");
    RunShell(std::string(GF_SYSTEM_PYTHON3) + " -c \"import h5py, numpy; f = h5py.File('" + (d / "NP1_60.h5").string() +
             "', 'a'); del f['depth']; f['depth'] = numpy.zeros((480, 640), numpy.float32)\"");
    cases.push_back({d, "NP1_60.h5", "uint16"});
  }
  {
    const fs::path d = broken("nan");
    RunShell(std::string(GF_SYSTEM_PYTHON3) + " -c \"import h5py, numpy; f = h5py.File('" +
             (d / "poses/NP5_30_pose.h5").string() + "', 'a'); f['H_table_from_reference_camera'][0, 0] = numpy.nan\"");
    cases.push_back({d, "NP5_30_pose.h5", "H_table_from_reference_camera"});
  }
  {
    const fs::path d = broken("nonrigid");
    RunShell(std::string(GF_SYSTEM_PYTHON3) + " -c \"import h5py; f = h5py.File('" +
             (d / "poses/NP5_120_pose.h5").string() + "', 'a'); f['H_table_from_reference_camera'][0, 0] *= 1.1\"");
    cases.push_back({d, "NP5_120_pose.h5", "rigid"});
  }
  {
    const fs::path d = broken("mask");
    cv::imwrite((d / "masks/NP5_150_mask.pbm").string(), cv::Mat(480, 640, CV_8U, cv::Scalar(255)));
    cases.push_back({d, "NP5_150_mask.pbm", "1280x1024"});
  }
  {
    const fs::path d = broken("missing");
    fs::remove(d / "NP5_210.jpg");
    cases.push_back({d, "NP5_210.jpg", "no such file"});
  }
  for (const auto& c : cases) {
    const fs::path out = c.in.string() + "_out";
    const Shell r = Graspforge("import bigbird --quiet --in " + c.in.string() + " --out " + out.string());
    testing::ExpectBadInputRefused(r, c.named, c.key, out);
  }
}

}  // namespace
}  // namespace gf
