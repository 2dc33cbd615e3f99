// Issue 15's target: a 100-object procedural dataset end to end on 2 cores in <= 10 minutes, i.e. 6 s
// an object. Runs the datasets/boxes-100 recipe (objects, then per box render, segment, fuse, mesh,
// grasps, sim, exemplar, labels; then labels merge and validate-labels) as `make -jJOBS` runs it
// (GF_BENCH_JOBS, default 2), with --threads of this bench, each graspforge command timed by GNU time
// (the recipe's GF variable, so the recipe's own command lines are the ones measured). Prints the
// whole run's time, the pace an object and where it goes, stage by stage, in wall and CPU seconds.
// GF_BENCH_OBJECTS=N runs the first N boxes only (the pace and the 100-object projection still hold
// for the stages an object repeats); --quick: 2 boxes, 8 views, the tests' small planner settings.
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench.h"
#include "testing/peak_memory.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

constexpr int kDatasetObjects = 100;
constexpr double kTargetSecondsPerObject = 6.0;

std::string Quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double ChildrenCpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  auto s = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  return s(ru.ru_utime) + s(ru.ru_stime);
}

struct StageTime {
  int runs = 0;
  double wall_s = 0, cpu_s = 0;
};

bool BenchDataset(const BenchContext& c) {
  const fs::path dir(c.work_dir);
  int objects = c.quick ? 2 : kDatasetObjects;
  if (const char* env = std::getenv("GF_BENCH_OBJECTS")) objects = std::max(1, std::min(kDatasetObjects, std::atoi(env)));
  // make -jJOBS: a user with 2 cores runs two objects' chains side by side, each stage on one thread,
  // which keeps both cores busy through every stage's serial parts (loading, writing, process start);
  // labels merge and validate-labels, alone at the end, on every core (DATASET_THREADS=0).
  int jobs = 2;
  if (const char* env = std::getenv("GF_BENCH_JOBS")) jobs = std::max(1, std::atoi(env));
  if (::access("/usr/bin/time", X_OK) != 0) {
    std::printf("  /usr/bin/time (GNU time, scripts/install-deps.sh) is missing: no stage split\n");
    return false;
  }
  std::string names;
  for (int i = 0; i < objects; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "box_%03d", i);
    names += (i ? " " : "") + std::string(name);
  }
  const fs::path times = dir / "stages.txt";
  const std::string gf = GraspforgeBinary().string();
  // One line a command: wall, user, system seconds, then the command line (the stage is its 2nd word).
  const std::string timed_gf = "/usr/bin/time -a -o " + Quoted(times.string()) + " -f 'gfstage %e %U %S %C' " + gf;
  std::string cmd = "env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -j" + std::to_string(jobs) + " -C " +
                    Quoted((SourceDir() / "datasets/boxes-100").string()) + " GRASPFORGE=" + Quoted(gf) +
                    " OUT=" + Quoted((dir / "out").string()) + " THREADS=" + std::to_string(c.threads) + " DATASET_THREADS=0" +
                    " PROGRESS=0 OBJECTS=" + Quoted(names) + " TEST_OBJECTS=" + Quoted(names.substr(names.rfind(' ') + 1)) +
                    " GF=" + Quoted(timed_gf);
  if (c.quick)
    cmd += " STEPS=8 STEP_DEG=45 GRASP_COUNT=10 AUGMENT=1 GRASP_FLAGS=" +
           Quoted("--set antipodal_samples=300 --set approach_samples=30 --set rotations=6 --set anneal.starts=4 "
                  "--set anneal.steps=40 --set anneal.polish_evaluations=20 --set robust_samples=4");
  const double cpu0 = ChildrenCpuSeconds();
  const testing::MeasuredRun run = testing::RunMeasured(cmd, dir / "make.log");
  const double cpu_s = ChildrenCpuSeconds() - cpu0;
  if (run.code != 0) {
    std::printf("  the recipe failed (exit %d); see %s\n", run.code, (dir / "make.log").string().c_str());
    return false;
  }
  // Per stage, in the recipe's order; the once-a-dataset stages apart from those an object repeats.
  const std::vector<std::string> per_object = {"render", "segment", "fuse", "mesh", "grasps", "sim", "exemplar", "labels"};
  const std::vector<std::string> once = {"objects", "labels merge", "validate-labels"};
  std::map<std::string, StageTime> stage;
  std::ifstream in(times);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string tag, bin, name, next;
    double wall = 0, user = 0, sys = 0;
    if (!(words >> tag >> wall >> user >> sys >> bin >> name) || tag != "gfstage") continue;
    if (name == "labels" && (words >> next) && next == "merge") name = "labels merge";
    StageTime& t = stage[name];
    ++t.runs;
    t.wall_s += wall;
    t.cpu_s += user + sys;
  }
  ReportFigure("objects", objects, "");
  ReportFigure("make jobs (objects at once)", jobs, "");
  ReportFigure("threads a stage (0 = all cores)", c.threads, "");
  ReportFigure("dataset time (wall)", run.seconds, "s");
  ReportFigure("dataset CPU time, all processes", cpu_s, "s");
  double object_wall = 0, object_cpu = 0;
  for (const auto& name : per_object) {
    const StageTime& t = stage[name];
    if (t.runs != objects) std::printf("  (%s ran %d times for %d objects)\n", name.c_str(), t.runs, objects);
    ReportFigure("  " + name + ", an object (wall)", t.wall_s / objects, "s");
    ReportFigure("  " + name + ", an object (CPU)", t.cpu_s / objects, "s");
    object_wall += t.wall_s / objects;
    object_cpu += t.cpu_s / objects;
  }
  double once_wall = 0;
  for (const auto& name : once) {
    ReportFigure("  " + name + " (once, wall)", stage[name].wall_s, "s");
    once_wall += stage[name].wall_s;
  }
  ReportFigure("per-object stages, an object (wall)", object_wall, "s");
  ReportFigure("per-object stages, an object (CPU)", object_cpu, "s");
  // What 2 otherwise idle cores would take at best: every CPU-second of the chain spread on both.
  ReportFigure("an object on 2 idle cores, CPU / 2 (lower bound)", object_cpu / 2, "s");
  ReportFigure("100 objects projected (wall)", (run.seconds - once_wall) / objects * kDatasetObjects + once_wall, "s");
  return ReportFigure("pace an object (wall, whole run / objects)", run.seconds / objects, "s", "<=",
                      kTargetSecondsPerObject);
}

}  // namespace
GF_REGISTER_BENCH("dataset",
                  "a 100-procedural-box dataset (datasets/boxes-100) end to end: pace an object and its stages",
                  BenchDataset);
}  // namespace gf::bench
