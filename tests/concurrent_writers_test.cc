// Two graspforge processes writing the same output folder at once (issue 16): the folder ends as
// exactly one of the two complete results (every file, byte for byte, and nothing else), no staging
// temporaries are left, both processes succeed, and a complete result that was already there never
// disappears while they replace it (a reader, or a kill at that moment, would find nothing).
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "io/mesh_io.h"
#include "testing/meshes.h"
#include "testing/run_graspforge.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using testing::FileBytes;
using testing::RunGraspforge;
using testing::RunShell;
using testing::TempDir;

// Every entry under `dir`: files with their bytes, folders as "<path>/" with no bytes.
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> s;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_directory())
      s[rel + "/"] = "";
    else
      s[rel] = FileBytes(e.path());
  }
  return s;
}

std::string Names(const fs::path& dir) {
  std::string names;
  for (const auto& e : fs::directory_iterator(dir)) names += e.path().filename().string() + " ";
  return names;
}

std::string RenderArgs(const fs::path& mesh, const fs::path& out, int seed) {
  // Six frames: small enough for several rounds, enough files that replacing a folder takes a while.
  return "render --mesh " + mesh.string() + " --out " + out.string() + " --steps 2 --seed " +
         std::to_string(seed) + " --threads 1 --quiet";
}

TEST(ConcurrentWriters, TwoRendersIntoOneFolderLeaveOneCompleteResult) {
  const fs::path dir = TempDir("concurrent_render");
  const fs::path mesh = TempDir("concurrent_render_mesh") / "box.ply";
  SaveMesh(mesh, testing::MakeBox({0.06, 0.08, 0.1}));
  const fs::path out = dir / "out";
  // The two results, each written alone (seeds 1 and 2 give different noise, so every image differs).
  std::map<std::string, std::string> result[2];
  for (int k = 0; k < 2; ++k) {
    const auto r = RunGraspforge(RenderArgs(mesh, out, k + 1));
    ASSERT_EQ(r.code, 0) << r.err;
    result[k] = Snapshot(out);
  }
  ASSERT_NE(result[0], result[1]);
  const auto earlier = RunGraspforge(RenderArgs(mesh, out, 3));
  ASSERT_EQ(earlier.code, 0) << earlier.err;

  const fs::path rc = TempDir("concurrent_render_rc");
  const std::string both = "(" + testing::GraspforgeBinary().string() + " " + RenderArgs(mesh, out, 1) +
                           "; echo $? > " + (rc / "a").string() + ") & (" + testing::GraspforgeBinary().string() +
                           " " + RenderArgs(mesh, out, 2) + "; echo $? > " + (rc / "b").string() + ") & wait";
  int seen[2] = {0, 0};
  for (int round = 0; round < 8; ++round) {
    // Odd rounds start with no output at all, even ones with a complete earlier result in place.
    if (round % 2) fs::remove_all(out);
    const bool had_result = fs::exists(out / "capture.json");
    std::atomic<bool> done{false};
    testing::CliResult shell;
    std::thread writers([&] {
      shell = RunShell(both);
      done = true;
    });
    long polls = 0, missing = 0;
    bool appeared = false;
    while (!done) {
      const bool there = fs::exists(out / "capture.json");
      appeared = appeared || there;
      if ((had_result || appeared) && !there) ++missing;
      ++polls;
      std::this_thread::yield();
    }
    writers.join();
    ASSERT_EQ(shell.code, 0) << shell.out;
    EXPECT_EQ(FileBytes(rc / "a"), "0\n") << "round " << round << ": the seed-1 writer failed";
    EXPECT_EQ(FileBytes(rc / "b"), "0\n") << "round " << round << ": the seed-2 writer failed";
    EXPECT_EQ(missing, 0) << "round " << round << ": a complete capture.json was missing in " << missing << " of "
                          << polls << " looks while the writers replaced it";
    const auto now = Snapshot(out);
    const int which = now == result[0] ? 0 : now == result[1] ? 1 : -1;
    EXPECT_NE(which, -1) << "round " << round << ": the folder is neither writer's complete result";
    if (which >= 0) ++seen[which];
    EXPECT_EQ(Names(dir), "out ") << "round " << round << ": temporaries left beside the output";
  }
  // Which writer commits last is up to the scheduler; each round's check above is what matters.
  std::printf("last writer: seed 1 in %d rounds, seed 2 in %d\n", seen[0], seen[1]);
}

}  // namespace
}  // namespace gf
