#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/camera.h"
#include "core/error.h"
#include "core/json_io.h"
#include "core/mesh.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/stored_path.h"
#include "core/random.h"
#include "core/transform.h"
#include "testing/temp_dir.h"

namespace fs = std::filesystem;
using namespace gf;

namespace {

using gf::testing::TempDir;

struct Inner {
  double radius_m = 0.5;
  void Serialize(OptionsVisitor* v) { v->Visit("radius_m", &radius_m, "radius (m)"); }
};
struct Opts {
  int count = 3;
  bool flag = false;
  std::string name = "box";
  Eigen::Vector3d point{1, 2, 3};
  std::vector<double> list{0.1, 0.2};
  Inner inner;
  void Serialize(OptionsVisitor* v) {
    v->Visit("count", &count, "how many");
    v->Visit("flag", &flag, "a flag");
    v->Visit("name", &name, "a name");
    v->Visit("point", &point, "a point");
    v->Visit("list", &list, "a list");
    v->Visit("inner", &inner, "nested");
  }
};

enum class Shape { kBox, kSphere };
inline constexpr EnumNames<Shape, 2> kShapeNames{{{Shape::kBox, "box"}, {Shape::kSphere, "sphere"}}};

struct Ranged {
  double voxel_m = 0.002;
  int steps = 4;
  double torsion_m = 0.0;
  std::vector<double> depths_m{0.0, 0.01};
  double free = 1.0;
  Shape shape = Shape::kBox;
  Inner inner;
  void Serialize(OptionsVisitor* v) {
    v->Visit("voxel_m", &voxel_m, "voxel edge (m)", Above(0));
    v->Visit("steps", &steps, "steps", AtLeast(1));
    v->Visit("torsion_m", &torsion_m, "torsion (m)", InRangeBelow(0, 0.05));
    v->Visit("depths_m", &depths_m, "depths (m)", Finite());
    v->Visit("free", &free, "anything but NaN");
    v->VisitEnum("shape", &shape, "the shape", kShapeNames);
    v->Visit("inner", &inner, "nested");
  }
};

}  // namespace

TEST(Options, RangesAreStatedOnceAndChecked) {
  EXPECT_EQ(CheckOptionRanges(Ranged{}), "");
  Ranged r;
  r.voxel_m = 0;
  EXPECT_EQ(CheckOptionRanges(r), "voxel_m must be > 0 (got 0)");
  r = {};
  r.steps = 0;
  EXPECT_EQ(CheckOptionRanges(r), "steps must be >= 1 (got 0)");
  r = {};
  r.torsion_m = 0.05;  // the upper bound is excluded
  EXPECT_EQ(CheckOptionRanges(r), "torsion_m must be in [0, 0.05) (got 0.05)");
  r.torsion_m = 0.0;
  EXPECT_EQ(CheckOptionRanges(r), "");
  r.depths_m = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(CheckOptionRanges(r).rfind("depths_m must be finite", 0), 0u);
  r = {};
  r.free = std::numeric_limits<double>::quiet_NaN();  // NaN and the infinities are outside every range
  EXPECT_EQ(CheckOptionRanges(r).rfind("free must be a finite number", 0), 0u);
  r.free = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckOptionRanges(r), "free must be a finite number (got inf)");
  r = {};
  r.voxel_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckOptionRanges(r), "voxel_m must be > 0 (got inf)");

  // The range is printed from the same statement, in --help and in options.yaml.
  const auto infos = DescribeOptions(Ranged{});
  EXPECT_EQ(infos[0].doc, "voxel edge (m), > 0");
  EXPECT_EQ(infos[2].doc, "torsion (m), in [0, 0.05)");
  EXPECT_EQ(infos[4].doc, "anything but NaN");
  EXPECT_EQ(infos[5].doc, "the shape, one of box sphere");
  EXPECT_EQ(infos[5].choices, (std::vector<std::string>{"box", "sphere"}));
  // Each key's documentation on its own line, after its value.
  const std::string yaml = OptionsToYaml(Ranged{});
  EXPECT_NE(yaml.find("\ntorsion_m: 0  # torsion (m), in [0, 0.05)\n"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.rfind("voxel_m: 0.002", 0), 0u) << yaml;
  EXPECT_NE(yaml.find("\ninner:  # nested\n  radius_m: 0.5  # radius (m)\n"), std::string::npos) << yaml;
}

TEST(Options, EnumsReadWriteAndRejectByName) {
  Ranged r;
  ApplyOptionOverrides({{"shape", "sphere"}}, &r);
  EXPECT_EQ(r.shape, Shape::kSphere);
  EXPECT_NE(OptionsToYaml(r).find("shape: sphere"), std::string::npos);
  try {
    ApplyOptionOverrides({{"shape", "cone"}}, &r);
    FAIL() << "an unknown enum name was accepted";
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "option 'shape': 'cone' is not one of box sphere");
  }
  EXPECT_EQ(r.shape, Shape::kSphere);  // unchanged by the rejected value
  EXPECT_THROW(ReadOptionsYamlText("shape: cone\n", "f.yaml", &r), InputError);
  Ranged back;
  ReadOptionsYamlText(OptionsToYaml(r), "f.yaml", &back);
  EXPECT_EQ(back.shape, Shape::kSphere);
  EXPECT_STREQ(NameOf(kShapeNames, Shape::kSphere), "sphere");
  EXPECT_FALSE(ParseEnum(kShapeNames, "cone").has_value());
}

TEST(Transform, JsonRoundTripIsRowMajor) {
  Eigen::Isometry3d T = RotZ(0.3);
  T.translation() = Eigen::Vector3d(1, 2, 3);
  const nlohmann::json j = TransformToJson(T);
  EXPECT_DOUBLE_EQ(j[0][3].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j[1][3].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j[0][1].get<double>(), -std::sin(0.3));
  EXPECT_TRUE(TransformFromJson(j).isApprox(T, 1e-15));
}

TEST(Transform, RejectsNonRigidAndNaN) {
  nlohmann::json j = TransformToJson(Eigen::Isometry3d::Identity());
  j[0][0] = 2.0;
  EXPECT_THROW(TransformFromJson(j), ValueError);
  j = TransformToJson(Eigen::Isometry3d::Identity());
  j[1][3] = std::nan("");
  EXPECT_THROW(TransformFromJson(j), ValueError);
  j = TransformToJson(Eigen::Isometry3d::Identity());
  j[2][2] = -1.0;  // reflection
  EXPECT_THROW(TransformFromJson(j), ValueError);
  EXPECT_THROW(TransformFromJson(nlohmann::json::array({1, 2, 3})), ValueError);
}

TEST(Transform, NearestRigidProjectsOntoSO3) {
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix3d noisy = R + 0.01 * Eigen::Matrix3d::Ones();
  Eigen::Isometry3d T = NearestRigid(noisy, Eigen::Vector3d::Zero());
  EXPECT_TRUE(IsRigid(T.matrix(), 1e-9));
  EXPECT_LT(RotationAngle(T.linear(), R), 0.02);
  EXPECT_NEAR(NearestRigid(-Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()).linear().determinant(), 1.0, 1e-12);
}

TEST(Transform, LookAtPointsZAtTarget) {
  const Eigen::Isometry3d T_w_c = LookAt({0.5, 0, 0.3}, {0, 0, 0.05}, Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d p_c = T_w_c.inverse() * Eigen::Vector3d(0, 0, 0.05);
  EXPECT_NEAR(p_c.x(), 0, 1e-12);
  EXPECT_NEAR(p_c.y(), 0, 1e-12);
  EXPECT_GT(p_c.z(), 0);
  // World up appears up in the image (negative y).
  const Eigen::Vector3d up_c = T_w_c.inverse() * Eigen::Vector3d(0, 0, 0.15);
  EXPECT_LT(up_c.y(), 0);
}

TEST(Camera, ProjectBackprojectRoundTrip) {
  PinholeCamera cam;
  const Eigen::Vector3d p(0.1, -0.05, 0.6);
  const Eigen::Vector2d uv = cam.Project(p);
  EXPECT_TRUE(cam.Backproject(uv.x(), uv.y(), p.z()).isApprox(p, 1e-12));
  EXPECT_TRUE(CameraFromJson(CameraToJson(cam)).K().isApprox(cam.K()));
  nlohmann::json bad = CameraToJson(cam);
  bad["fx"] = -1;
  EXPECT_THROW(CameraFromJson(bad), ValueError);
}

TEST(Random, DerivedGeneratorsAreDeterministicAndDistinct) {
  Rng a(7, {1, 2}), b(7, {1, 2}), c(7, {2, 1}), d(8, {1, 2});
  const uint64_t x = a.Next();
  EXPECT_EQ(x, b.Next());
  EXPECT_NE(x, c.Next());
  EXPECT_NE(x, d.Next());
  Rng r(1);
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double g = r.Normal();
    sum += g;
    sum2 += g * g;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(sum2 / n, 1.0, 0.05);
}

TEST(AtomicFile, WritesAndLeavesNothingOnFailure) {
  const fs::path dir = TempDir("atomic");
  WriteFileAtomic(dir / "a.txt", "hello");
  std::ifstream in(dir / "a.txt");
  std::string s;
  in >> s;
  EXPECT_EQ(s, "hello");
  EXPECT_THROW(WriteAtomic(dir / "a.txt",
                           [](const fs::path& tmp) {
                             std::ofstream(tmp) << "half";
                             throw Error("boom");
                           }),
               Error);
  std::ifstream again(dir / "a.txt");
  again >> s;
  EXPECT_EQ(s, "hello");  // the earlier output survives
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, StagingDirReplacesOnlyOnCommit) {
  const fs::path dir = TempDir("staging");
  WriteFileAtomic(dir / "out" / "old.txt", "old");
  {
    StagingDir s(dir / "out");
    WriteFileAtomic(s.path() / "new.txt", "new");
  }  // not committed
  EXPECT_TRUE(fs::exists(dir / "out" / "old.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  {
    StagingDir s(dir / "out");
    WriteFileAtomic(s.path() / "new.txt", "new");
    s.Commit();
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "new.txt"));
  EXPECT_FALSE(fs::exists(dir / "out" / "old.txt"));
}

// A killed run's temporaries (a process with that pid no longer exists).
static pid_t DeadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  ::waitpid(pid, nullptr, 0);
  return pid;
}

// A live child that is this same executable (as a concurrent graspforge writer would be), or another
// program (/bin/sleep: a process that got a killed writer's pid).
static pid_t LiveChild(bool same_executable) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!same_executable) ::execl("/bin/sleep", "sleep", "60", static_cast<char*>(nullptr));
    ::pause();
    ::_exit(0);
  }
  // Until exec has happened /proc/<pid>/exe still names this test.
  for (int i = 0; i < 200 && !same_executable; ++i) {
    std::error_code ec;
    if (fs::read_symlink("/proc/" + std::to_string(pid) + "/exe", ec).filename() == "sleep") break;
    ::usleep(10000);
  }
  return pid;
}

static void EndChild(pid_t pid) {
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
}

static fs::path MakeLeftover(const fs::path& dir, const std::string& name) {
  if (name.find(".partial-") != std::string::npos || name.find(".old-") != std::string::npos) {
    fs::create_directories(dir / name / "images");
    std::ofstream(dir / name / "images" / "a.png") << "x";
  } else {
    std::ofstream(dir / name) << "half";
  }
  return dir / name;
}

TEST(AtomicFile, NextWriteSweepsAKilledRunsTemporaries) {
  const fs::path dir = TempDir("sweep_next_write");
  const std::string dead = std::to_string(DeadPid());
  const fs::path partial = MakeLeftover(dir, ".labels.partial-" + dead + "-0");
  const fs::path old = MakeLeftover(dir, ".labels.old-" + dead + "-4");
  const fs::path tmp = MakeLeftover(dir, ".mesh.tmp-" + dead + "-2.ply");
  const fs::path unrelated = MakeLeftover(dir, ".hidden.tmp.ply");  // not our pattern: kept
  {
    StagingDir s(dir / "labels");
    WriteFileAtomic(s.path() / "manifest.jsonl", "{}\n");
    s.Commit();
  }
  EXPECT_FALSE(fs::exists(partial));
  EXPECT_FALSE(fs::exists(old));
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_TRUE(fs::exists(unrelated));
  EXPECT_TRUE(fs::exists(dir / "labels" / "manifest.jsonl"));

  const fs::path file_dir = TempDir("sweep_next_file");
  const fs::path tmp2 = MakeLeftover(file_dir, ".grasps.tmp-" + dead + "-0.json");
  WriteFileAtomic(file_dir / "grasps.json", "{}");
  EXPECT_FALSE(fs::exists(tmp2));
  EXPECT_EQ(std::distance(fs::directory_iterator(file_dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, SweepKeepsLiveWritersAndTakesReusedPids) {
  const fs::path dir = TempDir("sweep_owners");
  // This process's own live staging folder (made first: its constructor sweeps the folder too).
  StagingDir mine(dir / "labels");
  const pid_t writer = LiveChild(true), other = LiveChild(false);
  const fs::path live = MakeLeftover(dir, ".capture.partial-" + std::to_string(writer) + "-0");
  const fs::path reused = MakeLeftover(dir, ".capture.partial-" + std::to_string(other) + "-1");
  // The same pid and program, but the process started after the entry was last written: not its writer.
  const fs::path before = MakeLeftover(dir, ".cloud.tmp-" + std::to_string(writer) + "-7.ply");
  fs::last_write_time(before, fs::file_time_type::clock::now() - std::chrono::hours(1));
  // A leftover of an earlier process that had our pid.
  const fs::path own_leftover = MakeLeftover(dir, ".labels.partial-" + std::to_string(::getpid()) + "-999999");

  EXPECT_EQ(SweepStaleStaging(dir), 3u);
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(mine.path()));
  EXPECT_FALSE(fs::exists(reused));
  EXPECT_FALSE(fs::exists(before));
  EXPECT_FALSE(fs::exists(own_leftover));

  EndChild(writer);
  EndChild(other);
  EXPECT_EQ(SweepStaleStaging(dir), 1u);  // the writer is gone now
  EXPECT_FALSE(fs::exists(live));
  EXPECT_TRUE(fs::exists(mine.path()));
}

TEST(StoredPath, RelativeToTheHoldingFileAndBack) {
  EXPECT_EQ(PathRelativeToHolder("/data/out/cracker/capture", "/data/out/cracker/labels/labels.json"), "../capture");
  EXPECT_EQ(PathRelativeToHolder("/data/out/dataset/manifest.jsonl", "/data/out/dataset/validate_labels.json"),
            "manifest.jsonl");
  EXPECT_EQ(PathRelativeToHolder("/data/out/x/", "/data/out/x/a.json"), ".");
  EXPECT_EQ(PathRelativeToHolder("/data/out/cracker/capture/", "/data/out/cracker/labels/labels.json"), "../capture");
  // A relative argument is taken from the working folder, as the command line gave it.
  EXPECT_EQ(PathRelativeToHolder("mesh.ply", "sub/grasps.json"), "../mesh.ply");
  EXPECT_EQ(ResolveStoredPath("../capture", "/data/out/cracker/labels/labels.json"), "/data/out/cracker/capture");
  EXPECT_EQ(ResolveStoredPath("/old/absolute/capture", "/data/out/labels.json"), "/old/absolute/capture");
  EXPECT_EQ(ResolveStoredPath("", "/data/out/labels.json"), "");
}

TEST(Options, YamlRoundTripAndStrictKeys) {
  Opts o;
  o.count = 9;
  o.inner.radius_m = 0.25;
  o.point = {4, 5, 6};
  const std::string yaml = OptionsToYaml(o);
  Opts back;
  ReadOptionsYamlText(yaml, "test", &back);
  EXPECT_EQ(back.count, 9);
  EXPECT_DOUBLE_EQ(back.inner.radius_m, 0.25);
  EXPECT_TRUE(back.point.isApprox(Eigen::Vector3d(4, 5, 6)));
  // Numbers are written in their shortest exact form: as typed where they were typed, and every double
  // reads back bit for bit.
  o.list = {0.2, 0.1 + 0.2, 1.0 / 3, 1e-300};
  const std::string numbers = OptionsToYaml(o);
  EXPECT_NE(numbers.find("list: [0.2, 0.30000000000000004, 0.3333333333333333, 1e-300]"), std::string::npos)
      << numbers;
  ReadOptionsYamlText(numbers, "test", &back);
  EXPECT_EQ(back.list, o.list);

  Opts x;
  EXPECT_THROW(ReadOptionsYamlText("cuont: 3\n", "f.yaml", &x), InputError);
  EXPECT_THROW(ReadOptionsYamlText("inner: {raduis_m: 3}\n", "f.yaml", &x), InputError);
  EXPECT_THROW(ReadOptionsYamlText("count: many\n", "f.yaml", &x), InputError);
  EXPECT_THROW(ReadOptionsYamlText("point: [1, 2]\n", "f.yaml", &x), InputError);
  // Keys that are lists, maps or null name no option (fuzz_rig: `? -`, which threw yaml-cpp's own
  // exception); in a group too.
  for (const std::string bad : {"? -\n", "? [count]\n: 3\n", "? {count: 1}\n: 3\n", "? \n: 3\n", "inner: {? [a]: 1}\n"}) {
    try {
      ReadOptionsYamlText(bad, "f.yaml", &x);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("f.yaml: a key"), std::string::npos) << e.what();
    }
  }
  try {
    ReadOptionsYamlText("cuont: 3\n", "f.yaml", &x);
    FAIL() << "a misspelled key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.yaml: unknown option 'cuont'"), std::string::npos);
  }
}

TEST(Options, OverridesAndDescribe) {
  Opts o;
  ApplyOptionOverrides({{"count", "12"}, {"inner.radius_m", "0.1"}, {"flag", "true"}}, &o);
  EXPECT_EQ(o.count, 12);
  EXPECT_TRUE(o.flag);
  EXPECT_DOUBLE_EQ(o.inner.radius_m, 0.1);
  EXPECT_THROW(ApplyOptionOverrides({{"nope", "1"}}, &o), UsageError);
  // An empty value (`--split ''`) is the empty string, in a flag and in a file, not YAML's "null".
  ApplyOptionOverrides({{"name", ""}}, &o);
  EXPECT_EQ(o.name, "");
  o.name = "box";
  ReadOptionsYamlText("name:\n", "f.yaml", &o);
  EXPECT_EQ(o.name, "");
  ApplyOptionOverrides({{"name", "null"}}, &o);
  EXPECT_EQ(o.name, "");
  const auto infos = DescribeOptions(Opts{});
  ASSERT_EQ(infos.size(), 6u);
  EXPECT_EQ(infos[5].key, "inner.radius_m");
  EXPECT_EQ(infos[0].value, "3");
}

TEST(Parallel, CoversEveryIndexAndRethrows) {
  std::vector<int> hit(1000, 0);
  ParallelFor(hit.size(), 2, [&](size_t i) { hit[i] += 1; });
  for (int h : hit) EXPECT_EQ(h, 1);
  EXPECT_THROW(ParallelFor(10, 2, [](size_t i) { if (i == 5) throw WorkError("x"); }), WorkError);
}

TEST(JsonIo, ErrorsNameTheFile) {
  const fs::path dir = TempDir("json");
  WriteFileAtomic(dir / "bad.json", "{ not json");
  try {
    ReadJsonFile(dir / "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir / "bad.json");
    EXPECT_EQ(e.exit_code(), 3);
  }
  EXPECT_THROW(ReadJsonFile(dir / "missing.json"), InputError);
}

TEST(Mesh, MassPropertiesOfABox) {
  // A 0.1 x 0.2 x 0.3 box with corner at (1, 2, 3), outward triangles.
  TriMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    m.V.row(i) << 1 + (i & 1 ? 0.1 : 0), 2 + (i & 2 ? 0.2 : 0), 3 + (i & 4 ? 0.3 : 0);
  m.F.resize(12, 3);
  m.F << 0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7,
      1, 7, 5;
  const MassProperties mp = ComputeMassProperties(m, 1000.0);
  EXPECT_NEAR(mp.volume_m3, 0.006, 1e-12);
  EXPECT_NEAR(mp.mass_kg, 6.0, 1e-9);
  EXPECT_TRUE(mp.center_of_mass.isApprox(Eigen::Vector3d(1.05, 2.1, 3.15), 1e-12));
  EXPECT_NEAR(mp.inertia(0, 0), 6.0 / 12 * (0.04 + 0.09), 1e-9);
  EXPECT_NEAR(mp.inertia(2, 2), 6.0 / 12 * (0.01 + 0.04), 1e-9);
  EXPECT_NEAR(mp.inertia(0, 1), 0.0, 1e-9);
  m.F.col(1).swap(m.F.col(2));  // inside out
  EXPECT_THROW(ComputeMassProperties(m, 1000.0), ValueError);
}
