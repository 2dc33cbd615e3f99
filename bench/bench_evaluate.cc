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
#include "io/manifest.h"
#include "runtime/sample_inputs.h"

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

// This thread's CPU time (s): what one view's inference costs whatever else the machine runs.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// The full system (gpnet + srnet, evaluate's infer options) on `views` views of the test and val
// splits, one at a time on this thread: the median CPU time of RunInfer a view (ms), and of each stage.
void InferCpuPerView(const fs::path& manifest, InferInputs shared, int views, double* median_cpu_ms,
                     double* median_wall_ms) {
  InferOptions o = EvaluateOptions{}.infer;
  o.proposal = Proposal::kGpnet;
  o.refine = Refine::kSrnet;
  std::vector<double> cpu_ms, wall_ms;
  for (const LabelSample& s : ReadLabelManifest(manifest)) {
    if (int(cpu_ms.size()) >= views) break;
    if (s.split != "test" && s.split != "val") continue;
    InferInputs in = InferInputsFromSample(s, manifest);
    in.gpnet = shared.gpnet;
    in.srnet = shared.srnet;
    in.gripper = shared.gripper;
    in.seed = shared.seed;
    const double cpu0 = ThreadCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    RunInfer(in, o);
    wall_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu0));
  }
  *median_cpu_ms = cpu_ms.empty() ? 0 : Median(cpu_ms);
  *median_wall_ms = wall_ms.empty() ? 0 : Median(wall_ms);
}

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
    ReportFigure(std::string("infer ") + key + " per view (median, wall)", r.report["summary"][key].value("median_ms", 0.0),
                 "ms");
  }
  // Judged from CPU time, as the physics pass: on a shared machine the wall clock per view counts the
  // other sessions' work too (gpnet + srnet measured 174 ms a view in wall time at a load of 12 on 2
  // cores, 46 ms at a lighter load, and 20 ms of CPU time either way).
  double cpu_ms = 0, wall_ms = 0;
  InferCpuPerView(manifest, shared, c.quick ? 3 : 30, &cpu_ms, &wall_ms);
  ReportFigure("infer gpnet + srnet per view, one thread (median, wall)", wall_ms, "ms");
  ok &= ReportFigure("infer gpnet + srnet per view, one thread (median, CPU time)", cpu_ms, "ms", "<=", 150);
  return ok;
}

}  // namespace

GF_REGISTER_BENCH("evaluate", "evaluate's physics pass (>= 40 trials/s on 2 cores) and infer + refine per view (<= 150 ms)",
                  Run);

}  // namespace gf::bench
