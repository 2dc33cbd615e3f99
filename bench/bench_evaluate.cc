// graspforge bench evaluate: the physics pass of `graspforge evaluate` (issue 13: >= 40 trials per
// second on 2 cores) and its inference per view (gpnet + srnet <= 150 ms), on the demo dataset
// (DemoDataset(), bench.h) with evaluate's default systems (gpnet, naive x none, visible, srnet) on the
// paper's splits (test,val), a few views of each object.
// Weights: $GF_RUNTIME_WEIGHTS, else the tiny networks `make test` trains (<build>/tiny_training/weights),
// else the committed fixtures (tests/fixtures/runtime/weights: any weights do, the figures are times).
// The physics pass is timed from evaluate's own progress reports: it starts when the last view's
// inference reports and ends with the last trial's report.
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <opencv2/core.hpp>

#include "bench.h"
#include "core/statistics.h"
#include "evaluate/evaluate.h"
#include "gripper/gripper.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {


fs::path WeightsDir() {
  if (const char* env = std::getenv("GF_RUNTIME_WEIGHTS")) return env;
  std::error_code ec;
  if (fs::exists(BinaryDir() / "tiny_training/weights/gpnet.json", ec)) return BinaryDir() / "tiny_training/weights";
  return SourceDir() / "tests/fixtures/runtime/weights";
}

// The wall and CPU clocks at the last report of each phase of EvaluateManifest.
struct PhaseClock {
  std::mutex mutex;
  double wall_infer_end = 0, cpu_infer_end = 0, wall_physics_end = 0, cpu_physics_end = 0;
  size_t trials = 0;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();

  void operator()(size_t done, size_t total, const std::string& what) {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = CpuSeconds();
    std::lock_guard<std::mutex> lock(mutex);
    if (what == "physics") {
      wall_physics_end = std::max(wall_physics_end, wall);
      cpu_physics_end = std::max(cpu_physics_end, cpu);
      trials = std::max(trials, done);
    } else if (done == total) {
      wall_infer_end = wall;
      cpu_infer_end = cpu;
    }
  }
};

bool Run(const BenchContext& c) {
  const fs::path manifest = DemoDataset() / "dataset/manifest.jsonl";
  std::error_code ec;
  if (!fs::exists(manifest, ec)) {
    std::printf("  (no demo dataset at %s: run `make demo` or set GF_DEMO_DATASET)\n", manifest.string().c_str());
    return false;
  }
  const fs::path weights = WeightsDir();
  std::printf("  (dataset %s, weights %s)\n", manifest.string().c_str(), weights.string().c_str());
  const int threads = c.threads > 0 ? c.threads : 2;
  cv::setNumThreads(1);  // as evaluate with --threads: inference one view at a time, physics in parallel
  const OnnxNet gpnet(weights / "gpnet.json"), srnet(weights / "srnet.json");
  InferInputs shared;
  shared.gripper = LoadGripper(FindGripperFile("robotiq_2f85"));
  shared.gpnet = &gpnet;
  shared.srnet = &srnet;
  shared.seed = 1;
  EvaluateOptions o;  // evaluate's defaults: the systems and the simulation evaluate runs
  o.split = "test,val";
  o.max_per_object = c.quick ? 1 : 12;
  PhaseClock clock;
  const EvaluateResult r =
      EvaluateManifest(manifest, shared, o, [&](size_t d, size_t t, const std::string& w) { clock(d, t, w); }, threads);
  const double wall = clock.wall_physics_end - clock.wall_infer_end;
  const double cpu = clock.cpu_physics_end - clock.cpu_infer_end;
  const double trials = double(clock.trials);
  int successes = 0;
  for (const auto& [key, s] : r.report.at("summary").items())
    if (s.contains("physics")) successes += s["physics"].value("successes", 0);
  ReportFigure("views", double(r.report.at("samples").get<int>()), "views");
  ReportFigure("physics trials", trials, "trials");
  ReportFigure("physics lifts", trials > 0 ? successes / trials : 0, "fraction");
  ReportFigure("physics pass (" + std::to_string(threads) + " threads, wall)", wall, "s");
  ReportFigure("trial CPU time", trials > 0 ? 1000 * cpu / trials : 0, "ms");
  ReportFigure("trials per second (" + std::to_string(threads) + " threads, wall)", wall > 0 ? trials / wall : 0, "1/s");
  // Judged from CPU time: on a shared machine the wall clock counts other sessions' work too.
  bool ok = ReportFigure("physics trials per second, 2 cores from CPU time", cpu > 0 ? 2 * trials / cpu : 0, "1/s",
                         ">=", 40);
  for (const char* key : {"gpnet + none", "gpnet + visible", "gpnet + srnet", "naive + visible"}) {
    if (!r.report["summary"].contains(key)) continue;
    const double ms = r.report["summary"][key].value("median_ms", 0.0);
    if (std::string(key) == "gpnet + srnet")
      ok &= ReportFigure(std::string("infer ") + key + " per view (median)", ms, "ms", "<=", 150);
    else
      ReportFigure(std::string("infer ") + key + " per view (median)", ms, "ms");
  }
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("evaluate", "evaluate's physics pass (>= 40 trials/s on 2 cores) and infer + refine per view (<= 150 ms)",
                  Run);

}  // namespace gf::bench
