#include "segment/segment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_io.h"
#include "testing/noisy_box_capture.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

const std::vector<testing::SynthBox> kBox = {{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}}};

TEST(SegmentOptions, DefaultsAreValid) { EXPECT_EQ(SegmentOptions{}.Check(), ""); }

TEST(SegmentOptions, RejectsBadValues) {
  SegmentOptions o;
  o.plane_max_tilt_deg = 0;
  EXPECT_NE(o.Check(), "");
  o = {};
  o.max_empty_fraction = 1.5;
  EXPECT_NE(o.Check(), "");
}

std::vector<double> IoUs(const Capture& c) {
  std::vector<double> ious;
  for (const auto& f : c.frames) {
    const auto& cam = c.camera(f.camera).intrinsics;
    const cv::Mat mask = ReadMaskImage(c.path_of(f.mask), cam);
    const cv::Mat truth = ReadMaskImage(c.path_of("truth/mask/" + fs::path(f.depth).filename().string()), cam);
    ious.push_back(testing::MaskIoU(mask, truth));
  }
  return ious;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST(Segment, MatchesTruthWithCalibrationError) {
  const fs::path dir = testing::TempDir("calib");
  testing::SynthOptions so;
  so.steps = 6;
  so.calib_offset_z_m = 0.004;  // a few mm of calibration error: RANSAC must absorb it
  so.calib_tilt_deg = 0.5;
  testing::WriteSyntheticCapture(dir, kBox, so);
  const SegmentResult r = SegmentCapture(dir, {}, 2);
  EXPECT_EQ(r.frames, 18u);
  EXPECT_EQ(r.empty_frames, 0u);
  EXPECT_EQ(r.fitted_planes, 18u);
  EXPECT_GT(r.max_plane_correction_m, 0.002);
  const Capture c = ReadCapture(dir);
  ASSERT_FALSE(c.frames[0].mask.empty());
  const auto ious = IoUs(c);
  EXPECT_GE(Median(ious), 0.95);
  EXPECT_GE(*std::min_element(ious.begin(), ious.end()), 0.9);
}

TEST(Segment, WithoutPlaneFitCalibrationErrorHurts) {
  // The same error with the RANSAC search window too small to find the table: the calibrated
  // plane is used, which shows the fit above is what makes segmentation tolerant.
  const fs::path dir = testing::TempDir("nofit");
  testing::SynthOptions so;
  so.steps = 2;
  so.calib_offset_z_m = 0.008;  // the table then looks 8 mm high
  testing::WriteSyntheticCapture(dir, kBox, so);
  SegmentOptions o;
  o.plane_search_m = 0.002;
  o.max_empty_fraction = 1.0;
  const SegmentResult r = SegmentCapture(dir, o, 1);
  EXPECT_LT(r.fitted_planes, r.frames);
  EXPECT_FALSE(r.warnings.empty());
  EXPECT_LT(Median(IoUs(ReadCapture(dir))), 0.9);
}

TEST(Segment, EmptySceneIsAnErrorAndWritesNothing) {
  const fs::path dir = testing::TempDir("empty");
  testing::SynthOptions so;
  so.steps = 2;
  testing::WriteSyntheticCapture(dir, {}, so);
  const std::string before = ReadJsonFile(dir / "capture.json").dump();
  try {
    SegmentCapture(dir, {}, 1);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "mask"));
  EXPECT_EQ(ReadJsonFile(dir / "capture.json").dump(), before);
}

TEST(Segment, SomeEmptyFramesGiveWarnings) {
  const fs::path dir = testing::TempDir("someempty");
  testing::SynthOptions so;
  so.steps = 2;
  testing::WriteSyntheticCapture(dir, kBox, so);
  // Replace one frame's depth by a view of the bare table.
  const fs::path other = testing::TempDir("someempty_bare");
  testing::WriteSyntheticCapture(other, {}, so);
  fs::copy_file(other / "depth/cam0_000.png", dir / "depth/cam0_000.png", fs::copy_options::overwrite_existing);
  const SegmentResult r = SegmentCapture(dir, {}, 1);
  EXPECT_EQ(r.empty_frames, 1u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("cam0_000.png"), std::string::npos);
}

TEST(Segment, RgbOfAnotherSizeIsAnInputError) {
  const fs::path dir = testing::TempDir("rgbsize");
  testing::SynthOptions so;
  so.steps = 2;
  testing::WriteSyntheticCapture(dir, kBox, so);
  cv::imwrite((dir / "rgb/cam1_001.png").string(), cv::Mat(10, 12, CV_8UC3, cv::Scalar(0)));
  try {
    SegmentCapture(dir, {}, 2);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam1_001.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "mask"));
}

TEST(Segment, KeepsHandleHoleOpenAndFillsInvalidHoles) {
  // A frame-sized synthetic depth: table at 0.5 m with a raised square ring whose hole shows the
  // table, and a raised square with an enclosed hole of missing depth.
  CaptureCamera cam;
  cam.intrinsics = {};
  cam.T_table_cam = LookAt({0, 0, 0.5}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  cv::Mat depth(480, 640, CV_16U, cv::Scalar(500));
  depth(cv::Rect(230, 200, 80, 80)).setTo(450);
  depth(cv::Rect(250, 220, 40, 40)).setTo(500);  // table through the ring
  depth(cv::Rect(340, 200, 80, 80)).setTo(450);
  depth(cv::Rect(360, 220, 20, 20)).setTo(0);  // no reading inside
  SegmentOptions o;
  o.min_component_fraction = 0.0;
  const FrameSegmentation s = SegmentDepth(depth, 0.001, cam, o);
  EXPECT_TRUE(s.plane.fitted);
  EXPECT_EQ(s.mask.at<uint8_t>(240, 270), 0);
  EXPECT_EQ(s.mask.at<uint8_t>(205, 235), 255);
  EXPECT_EQ(s.mask.at<uint8_t>(230, 370), 255);
  EXPECT_EQ(s.mask.at<uint8_t>(400, 300), 0);
}

TEST(ReadImageSize, ReadsPngHeaderAndRejectsGarbage) {
  const fs::path dir = testing::TempDir("size");
  cv::imwrite((dir / "a.png").string(), cv::Mat(7, 9, CV_8U, cv::Scalar(0)));
  EXPECT_EQ(ReadImageSize(dir / "a.png"), cv::Size(9, 7));
  WriteFileAtomic(dir / "b.png", "not an image at all");
  EXPECT_THROW(ReadImageSize(dir / "b.png"), InputError);
  EXPECT_THROW(ReadImageSize(dir / "missing.png"), InputError);
}

}  // namespace
}  // namespace gf
