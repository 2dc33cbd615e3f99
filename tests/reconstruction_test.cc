// Acceptance figures of segment -> fuse -> mesh on rendered D435 captures (lib/render) of a YCB box and
// a mug with its cavity and handle, at a reduced frame count so it fits CI. The full measurement over
// eight objects at 216 frames is `graspforge bench fuse`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>

#include "fuse/fuse.h"
#include "mesh/mesh.h"
#include "objects/objects.h"
#include "render/render.h"
#include "segment/segment.h"
#include "testing/reconstruction_accuracy.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::CloudScores;
using testing::MaskIoUs;
using testing::MeshScores;
using testing::Percentile;
using testing::ScoreCloud;
using testing::ScoreMesh;

struct Outcome {
  std::vector<double> ious;
  CloudScores cloud;
  MeshScores mesh;
  MeshResult result;
};

Outcome Reconstruct(const std::string& name, const TriMesh& truth, int steps) {
  const fs::path dir = fs::temp_directory_path() / ("gf_recon_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  RenderOptions ro;
  ro.steps = steps;
  ro.turntable_step_deg = 360.0 / steps;
  RenderCapture(truth, DefaultRig(), ro, dir, 7, 2);
  SegmentCapture(dir, {}, 2);
  const Capture c = ReadCapture(dir);
  Outcome o;
  o.ious = MaskIoUs(c);
  const FuseResult f = FuseCapture(c, {}, 2);
  o.cloud = ScoreCloud(f.cloud, truth, 2);
  o.result = BuildMesh(f.cloud, {}, 2);
  o.mesh = ScoreMesh(o.result.mesh, truth, 2);
  fs::remove_all(dir);
  return o;
}

// Tolerances from the figures measured on main (render seed 7, so reproducible): box | mug
//   cloud median 0.08 | 0.11 mm, p95 0.26 | 0.42 mm, chamfer 0.15 | 0.14 mm, box volume error 0.59 %,
//   box COM 0.08 mm, coverage 0.995 | 0.989.
// Allowed about 1.5-2.5x the larger figure: a change that doubles an error fails.
void ExpectAccurate(const Outcome& o, bool box) {
  EXPECT_GE(Percentile(o.ious, 0.5), 0.95);
  EXPECT_LE(o.cloud.median_m, 0.0002);
  EXPECT_LE(o.cloud.p95_m, 0.0006);
  EXPECT_GE(o.cloud.coverage, 0.98);
  EXPECT_TRUE(o.mesh.watertight);
  EXPECT_TRUE(o.mesh.manifold);
  EXPECT_TRUE(o.result.topology.watertight());
  EXPECT_LE(o.mesh.chamfer_m, 0.00025);
  if (box) {
    EXPECT_LE(o.mesh.volume_error, 0.012);
    EXPECT_LE(o.mesh.com_error_m, 0.0002);
  }
  std::printf("IoU median %.3f p05 %.3f | cloud median %.2f mm p95 %.2f mm coverage %.3f | chamfer %.2f mm "
              "volume error %.2f%% COM %.2f mm\n",
              Percentile(o.ious, 0.5), Percentile(o.ious, 0.05), o.cloud.median_m * 1e3, o.cloud.p95_m * 1e3,
              o.cloud.coverage, o.mesh.chamfer_m * 1e3, o.mesh.volume_error * 100, o.mesh.com_error_m * 1e3);
}

// All 72 turntable steps for the thin gelatin box (its surface coverage needs every view) and a third
// for the mug; the IoU criterion ("0.90 in 95% of frames") is over all frames of both, as in the
// benchmark.
TEST(Reconstruction, GelatinBoxAndMug) {
  const Outcome box = Reconstruct("gelatin", MakeYcbBox("gelatin"), 72);
  ExpectAccurate(box, true);
  const Outcome mug = Reconstruct("mug", MakeMug(), 24);
  ExpectAccurate(mug, false);
  std::vector<double> all = box.ious;
  all.insert(all.end(), mug.ious.begin(), mug.ious.end());
  const double good = std::count_if(all.begin(), all.end(), [](double x) { return x >= 0.9; }) /
                      static_cast<double>(all.size());
  EXPECT_GE(good, 0.95);
  // The combined figure is the acceptance criterion (0.90 in 95% of frames) and measures 0.951 here
  // (274 of 288): one more bad frame fails it. Per object, measured: the box has 14 frames below 0.90
  // of 216 (the edge-on views at two turntable angles, IoU down to 0.80), the mug none of 72; allowed
  // 16 and 1, and the box's worst frames above 0.75 (measured 0.80).
  const auto bad = [](const std::vector<double>& v) {
    return std::count_if(v.begin(), v.end(), [](double x) { return x < 0.9; });
  };
  EXPECT_LE(bad(box.ious), 16);
  EXPECT_LE(bad(mug.ious), 1);
  EXPECT_GE(*std::min_element(box.ious.begin(), box.ious.end()), 0.75);
  EXPECT_GE(*std::min_element(mug.ious.begin(), mug.ious.end()), 0.90);
  std::printf("frames with IoU >= 0.90: %.3f (below: box %ld of %zu, mug %ld of %zu)\n", good, long(bad(box.ious)),
              box.ious.size(), long(bad(mug.ious)), mug.ious.size());
}

}  // namespace
}  // namespace gf
