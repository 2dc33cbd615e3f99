#include "bench.h"

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace gf::bench {

double CpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

namespace {
std::vector<Benchmark>& BenchTable() {
  static std::vector<Benchmark> table;
  return table;
}
}  // namespace

std::filesystem::path SourceDir() { return GF_SOURCE_DIR; }
std::filesystem::path BinaryDir() { return GF_BINARY_DIR; }
std::filesystem::path GraspforgeBinary() { return BinaryDir() / "bin" / "graspforge"; }

std::filesystem::path DemoDataset() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("GF_DEMO_DATASET")) return env;
  std::error_code ec;
  const fs::path demo = SourceDir() / "datasets/ycb-boxes/out";
  // `make test`'s copy (the demo_dataset test builds it into the build folder) when `make demo` has not run.
  if (!fs::exists(demo / "dataset", ec) && fs::exists(BinaryDir() / "demo_dataset/dataset", ec))
    return BinaryDir() / "demo_dataset";
  return demo;
}

RegisterBench::RegisterBench(Benchmark bench) { BenchTable().push_back(std::move(bench)); }

const std::vector<Benchmark>& Benchmarks() {
  auto& t = BenchTable();
  std::sort(t.begin(), t.end(), [](const Benchmark& a, const Benchmark& b) { return a.name < b.name; });
  return t;
}

bool ReportFigure(const std::string& name, double value, const std::string& unit, const std::string& op,
                  double target) {
  const bool ok = op == "<=" ? value <= target : op == ">=" ? value >= target : false;
  std::printf("  %-40s %12.4g %-10s (target %s %g: %s)\n", (name + ":").c_str(), value, unit.c_str(),
              op.c_str(), target, ok ? "ok" : "MISSED");
  std::fflush(stdout);
  return ok;
}

void ReportFigure(const std::string& name, double value, const std::string& unit) {
  std::printf("  %-40s %12.4g %s\n", (name + ":").c_str(), value, unit.c_str());
  std::fflush(stdout);
}

}  // namespace gf::bench
