// Long captures (issue 16): fuse reads the frames a chunk at a time and keeps only the grid, so its
// peak memory at 2,000 frames is its peak at 200 (holding every frame's masked depth and samples, as
// it once did, costs ~45 kB a frame here: 80 MB more at 2,000).
#include <gtest/gtest.h>

#include <cstdio>

#include "testing/noisy_box_capture.h"
#include "testing/peak_memory.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

TEST(LongCapture, FusePeakMemoryDoesNotGrowWithTheFrames) {
  testing::SynthOptions so;
  so.width = 640, so.height = 480, so.fx = so.fy = 384;
  so.steps = 4;  // 12 distinct frames, named again and again
  double peak_mb[2] = {0, 0};
  const size_t frames[2] = {200, 2000};
  for (int k = 0; k < 2; ++k) {
    const fs::path dir = testing::TempDir("long_capture_" + std::to_string(frames[k]));
    testing::WriteSyntheticCapture(dir / "capture", {{{-0.03, -0.04, 0.0}, {0.03, 0.04, 0.08}}}, so);
    testing::RepeatFrames(dir / "capture", frames[k], /*truth_masks=*/true);
    const auto r = testing::RunMeasured(testing::GraspforgeBinary().string() + " fuse --capture " +
                                            (dir / "capture").string() + " --out " + (dir / "cloud.ply").string() +
                                            " --threads 2 --quiet",
                                        dir / "fuse.log");
    ASSERT_EQ(r.code, 0) << testing::FileBytes(dir / "fuse.log");
    peak_mb[k] = r.peak_mb;
  }
  // The margin covers what does grow: capture.json's frame list and the bounds' extreme values.
  std::printf("fuse peak: %.1f MB at 200 frames, %.1f MB at 2,000\n", peak_mb[0], peak_mb[1]);
  EXPECT_LE(peak_mb[1], peak_mb[0] + 12) << "peak " << peak_mb[0] << " MB at 200 frames, " << peak_mb[1]
                                         << " MB at 2,000";
}

}  // namespace
}  // namespace gf
