// Bad input through the real binary: every case exits 3 with the file and the reason on stderr, and
// writes nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/atomic_file.h"
#include "core/json_io.h"
#include "io/cloud_io.h"
#include "testing/noisy_box_capture.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

const testing::SynthBox kBox{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}};

using testing::CliResult;
using testing::TempDir;

// Every command quietly: its stderr then holds only the error line.
CliResult Graspforge(const std::string& args) { return testing::RunGraspforge(args + " --quiet"); }

fs::path Capture2(const std::string& name) {
  const fs::path dir = TempDir(name);
  testing::SynthOptions so;
  so.steps = 2;
  testing::WriteSyntheticCapture(dir, {kBox}, so);
  return dir;
}

std::string Slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void ExpectSegmentFails(const fs::path& dir, const std::string& needle) {
  const std::string before = Slurp(dir / "capture.json");
  const CliResult r = Graspforge("segment --capture " + dir.string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "mask"));
  EXPECT_EQ(Slurp(dir / "capture.json"), before);
}

TEST(ReconstructionCli, BinaryExists) {
  ASSERT_TRUE(fs::exists(testing::GraspforgeBinary())) << testing::GraspforgeBinary();
}

TEST(ReconstructionCli, MissingDepthImage) {
  const fs::path dir = Capture2("missing");
  fs::remove(dir / "depth/cam2_001.png");
  ExpectSegmentFails(dir, "cam2_001.png: missing");
}

TEST(ReconstructionCli, UnreadableDepthImage) {
  const fs::path dir = Capture2("garbage");
  WriteFileAtomic(dir / "depth/cam0_000.png", "definitely not a PNG");
  ExpectSegmentFails(dir, "cam0_000.png: unreadable");
}

// A cut-off or damaged PNG: our one line on stderr, not libpng's own "libpng error: ..." before it.
TEST(ReconstructionCli, TruncatedOrCorruptPngGivesOnlyOurMessage) {
  for (const std::string how : {"truncated", "corrupt"}) {
    const fs::path dir = Capture2("png_" + how);
    std::string png = Slurp(dir / "depth/cam0_000.png");
    ASSERT_GT(png.size(), 200u);
    if (how == "truncated")
      png.resize(png.size() / 2);
    else
      png[png.size() / 2] ^= 0x55;
    WriteFileAtomic(dir / "depth/cam0_000.png", png);
    const std::string needle = "cam0_000.png: unreadable 16-bit depth image: " + how + " PNG";
    ExpectSegmentFails(dir, needle);
    const CliResult r = Graspforge("segment --capture " + dir.string());
    EXPECT_EQ(r.err.find("libpng"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(ReconstructionCli, RgbAndDepthOfDifferentSizes) {
  const fs::path dir = Capture2("sizes");
  cv::imwrite((dir / "rgb/cam1_000.png").string(), cv::Mat(240, 300, CV_8UC3, cv::Scalar(0)));
  ExpectSegmentFails(dir, "cam1_000.png: RGB image is 300x240");
}

TEST(ReconstructionCli, NanAndNonRigidCameraPoses) {
  for (const std::string bad : {"nan", "scaled"}) {
    const fs::path dir = Capture2("pose_" + bad);
    nlohmann::json j = ReadJsonFile(dir / "capture.json");
    if (bad == "nan")
      j["cameras"][1]["T_table_cam"][0][3] = "NaN";
    else
      for (int r = 0; r < 3; ++r) j["cameras"][1]["T_table_cam"][r][r] = 2.0 * j["cameras"][1]["T_table_cam"][r][r].get<double>();
    std::string text = j.dump();
    if (bad == "nan") {
      const auto at = text.find("\"NaN\"");
      text.replace(at, 5, "NaN");  // a bare NaN, as some writers emit
    }
    WriteFileAtomic(dir / "capture.json", text);
    ExpectSegmentFails(dir, "capture.json");
    const CliResult f = Graspforge("fuse --capture " + dir.string() + " --out " + (dir / "cloud.ply").string());
    EXPECT_EQ(f.code, 3) << f.err;
    EXPECT_FALSE(fs::exists(dir / "cloud.ply"));
  }
}

TEST(ReconstructionCli, UnsegmentedAndAllEmptyMasks) {
  const fs::path dir = Capture2("empty");
  const fs::path cloud = dir / "cloud.ply";
  CliResult r = Graspforge("fuse --capture " + dir.string() + " --out " + cloud.string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("segment"), std::string::npos) << r.err;
  Capture c = ReadCapture(dir);
  for (auto& f : c.frames) {
    f.mask = "mask/" + fs::path(f.depth).filename().string();
    WritePng(dir / f.mask, cv::Mat(240, 320, CV_8U, cv::Scalar(0)));
  }
  WriteCapture(c);
  r = Graspforge("fuse --capture " + dir.string() + " --out " + cloud.string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("capture.json: every mask is empty"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(cloud));
  // A bare table: segmentation itself refuses.
  const fs::path bare = TempDir("bare");
  testing::SynthOptions so;
  so.steps = 2;
  testing::WriteSyntheticCapture(bare, {}, so);
  ExpectSegmentFails(bare, "empty masks");
}

TEST(ReconstructionCli, CloudWithTooFewPoints) {
  const fs::path dir = TempDir("fewpoints");
  OrientedCloud c;
  c.points = Eigen::MatrixX3d::Random(20, 3) * 0.05;
  c.normals = Eigen::MatrixX3d::Random(20, 3);
  WriteCloud(dir / "cloud.ply", c);
  const CliResult r = Graspforge("mesh --cloud " + (dir / "cloud.ply").string() + " --out " + (dir / "mesh.ply").string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("cloud.ply: too few points"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "mesh.ply"));
  EXPECT_FALSE(fs::exists(dir / "mesh.json"));
  const CliResult m = Graspforge("mesh --cloud " + (dir / "nothere.ply").string() + " --out " + (dir / "mesh.ply").string());
  EXPECT_EQ(m.code, 3) << m.err;
  EXPECT_NE(m.err.find("nothere.ply: missing"), std::string::npos) << m.err;
}

TEST(ReconstructionCli, SegmentFuseMeshSucceedOnAGoodCapture) {
  const fs::path dir = TempDir("good");
  testing::SynthOptions so;
  so.steps = 8;
  testing::WriteSyntheticCapture(dir, {kBox}, so);
  EXPECT_EQ(Graspforge("segment --capture " + dir.string()).code, 0);
  EXPECT_TRUE(fs::exists(dir / "segment.options.yaml"));
  EXPECT_EQ(Graspforge("fuse --capture " + dir.string() + " --out " + (dir / "cloud.ply").string()).code, 0);
  const CliResult m = Graspforge("mesh --cloud " + (dir / "cloud.ply").string() + " --out " + (dir / "mesh.ply").string() +
                                 " --mass 0.3");
  EXPECT_EQ(m.code, 0) << m.err;
  const nlohmann::json j = ReadJsonFile(dir / "mesh.json");
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_NEAR(j["mass_kg"].get<double>(), 0.3, 1e-9);
  EXPECT_NEAR(j["volume_m3"].get<double>(), 0.06 * 0.08 * 0.08, 0.06 * 0.06 * 0.08 * 0.08);
}

}  // namespace
}  // namespace gf
