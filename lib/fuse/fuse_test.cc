#include "fuse/fuse.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "core/error.h"
#include "io/cloud_io.h"
#include "segment/segment.h"
#include "testing/noisy_box_capture.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

const testing::SynthBox kBox{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}};

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

TEST(FuseOptions, DefaultsAreValid) { EXPECT_EQ(FuseOptions{}.Check(), ""); }

TEST(FuseOptions, RejectsTruncationBelowVoxel) {
  FuseOptions o;
  o.truncation_m = 0.001;
  EXPECT_NE(o.Check(), "");
}

TEST(CloudIo, RoundTripAndErrors) {
  const fs::path dir = testing::TempDir("io");
  OrientedCloud c;
  c.points.resize(3, 3);
  c.points << 0, 0, 0, 1, 0, 0, 0, 1, 0.5;
  c.normals.resize(3, 3);
  c.normals << 0, 0, 1, 1, 0, 0, 0, 0.6, 0.8;
  WriteCloud(dir / "c.ply", c);
  const OrientedCloud r = ReadCloud(dir / "c.ply");
  ASSERT_EQ(r.size(), 3);
  EXPECT_TRUE(r.points.isApprox(c.points, 1e-6));
  EXPECT_TRUE(r.normals.isApprox(c.normals, 1e-6));
  EXPECT_THROW(ReadCloud(dir / "missing.ply"), InputError);
  {
    std::ofstream f(dir / "junk.ply");
    f << "this is not a ply file\n";
  }
  EXPECT_THROW(ReadCloud(dir / "junk.ply"), InputError);
  {
    std::ofstream f(dir / "nonormals.ply");
    f << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
         "end_header\n0 0 0\n1 1 1\n";
  }
  try {
    ReadCloud(dir / "nonormals.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("normals"), std::string::npos) << e.what();
  }
}

struct Fused {
  Capture capture;
  FuseResult result;
};

Fused SegmentAndFuse(const std::string& name, testing::SynthOptions so, FuseOptions fo = {}) {
  const fs::path dir = testing::TempDir(name);
  testing::WriteSyntheticCapture(dir, {kBox}, so);
  SegmentCapture(dir, {}, 2);
  Fused f;
  f.capture = ReadCapture(dir);
  f.result = FuseCapture(f.capture, fo, 2);
  return f;
}

TEST(Fuse, BoxCloudLiesOnTheSurfaceCoversItAndPointsOut) {
  testing::SynthOptions so;
  so.steps = 12;
  so.width = 640;
  so.height = 480;
  so.fx = so.fy = 384;
  const Fused f = SegmentAndFuse("box", so);
  const OrientedCloud& c = f.result.cloud;
  ASSERT_GT(c.size(), 1000);
  EXPECT_EQ(f.result.views_used, 36u);
  std::vector<double> d;
  size_t outward = 0;
  const Eigen::Vector3d centre = 0.5 * (kBox.lo + kBox.hi);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.points.row(i).transpose();
    d.push_back(testing::BoxSurfaceDistance(p, kBox));
    if (c.normals.row(i).dot((p - centre).transpose()) > 0) ++outward;
  }
  // Measured on this capture (deterministic): median 0.132 mm, p95 0.446 mm, 7 of 9055 normals
  // inward (0.08%). Limits: 1.5x the measured distances (rounded up to 0.01 mm), 2.5x the inward
  // fraction. A 1 mm bias of every depth reading fails them (median 0.33 mm); the 1 mm / 3 mm limits
  // these replace still passed a 2 mm bias.
  EXPECT_LE(Percentile(d, 0.5), 0.00020);
  EXPECT_LE(Percentile(d, 0.95), 0.00067);
  EXPECT_GE(static_cast<double>(outward) / c.size(), 0.998);

  // Coverage of the sides and the top (the underside is never seen): a grid of surface samples.
  size_t covered = 0, total = 0;
  auto check = [&](const Eigen::Vector3d& s) {
    ++total;
    for (Eigen::Index i = 0; i < c.size(); ++i)
      if ((c.points.row(i).transpose() - s).squaredNorm() < 9e-6) {
        ++covered;
        return;
      }
  };
  for (double a = 0.05; a < 1; a += 0.1)
    for (double b = 0.05; b < 1; b += 0.1) {
      const Eigen::Vector3d lo = kBox.lo, hi = kBox.hi, e = hi - lo;
      check({lo.x() + a * e.x(), lo.y() + b * e.y(), hi.z()});
      check({lo.x(), lo.y() + a * e.y(), lo.z() + b * e.z()});
      check({hi.x(), lo.y() + a * e.y(), lo.z() + b * e.z()});
      check({lo.x() + a * e.x(), lo.y(), lo.z() + b * e.z()});
      check({lo.x() + a * e.x(), hi.y(), lo.z() + b * e.z()});
    }
  // Measured: 499 of 500 samples covered; the limit allows 2 misses.
  EXPECT_GE(static_cast<double>(covered) / total, 0.996) << covered << " of " << total;
}

TEST(Fuse, DeterministicForAnyThreadCount) {
  testing::SynthOptions so;
  so.steps = 4;
  const fs::path dir = testing::TempDir("det");
  testing::WriteSyntheticCapture(dir, {kBox}, so);
  SegmentCapture(dir, {}, 2);
  const Capture c = ReadCapture(dir);
  const FuseResult a = FuseCapture(c, {}, 1), b = FuseCapture(c, {}, 2);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  EXPECT_EQ(a.cloud.points, b.cloud.points);
}

TEST(Fuse, IcpRefinementReducesTheResidualOfAMiscalibratedCamera) {
  testing::SynthOptions so;
  so.steps = 12;
  so.calib_camera = 1;
  so.calib_offset_x_m = 0.004;
  so.calib_tilt_deg = 0.5;
  FuseOptions fo;
  fo.refine_poses = true;
  const Fused f = SegmentAndFuse("icp", so, fo);
  EXPECT_TRUE(f.result.refined);
  EXPECT_GT(f.result.icp_rmse_before_m, 1.5 * f.result.icp_rmse_after_m)
      << f.result.icp_rmse_before_m << " -> " << f.result.icp_rmse_after_m;
  ASSERT_EQ(f.result.camera_corrections.size(), 3u);
  // Camera 1 was moved by +4 mm in x: its correction undoes most of it.
  const Eigen::Vector3d t = f.result.camera_corrections[1].second.translation();
  EXPECT_LT(std::abs(t.x() + 0.004), 0.0015) << t.transpose();
}

TEST(Fuse, FrameWithoutMaskAndAllEmptyMasksAreInputErrors) {
  testing::SynthOptions so;
  so.steps = 2;
  const fs::path dir = testing::TempDir("nomask");
  Capture c = testing::WriteSyntheticCapture(dir, {kBox}, so);
  EXPECT_THROW(FuseCapture(ReadCapture(dir), {}, 1), InputError);  // not segmented
  fs::create_directories(dir / "mask");
  for (auto& f : c.frames) {
    f.mask = "mask/" + fs::path(f.depth).filename().string();
    WritePng(dir / f.mask, cv::Mat(so.height, so.width, CV_8U, cv::Scalar(0)));
  }
  WriteCapture(c);
  try {
    FuseCapture(ReadCapture(dir), {}, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gf
