// graspforge-bench (`graspforge bench` runs it): the benchmarks, one bench/bench_<stage>.cc each,
// registered with GF_REGISTER_BENCH. A benchmark prints its own figures (one "name: value unit" line
// each) to stdout and returns true when every target it checks is met, so `make bench` shows at a
// glance what holds. Built only when the stages it measures are; never part of the graspforge binary.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace gf::bench {

/// The source tree this binary was built from (scripts/, bench/, datasets/).
std::filesystem::path SourceDir();
/// The build folder this binary was built in (bin/, the `demo_dataset` test's output).
std::filesystem::path BinaryDir();
/// The graspforge binary of this build (BinaryDir()/bin/graspforge), for benchmarks that time commands.
std::filesystem::path GraspforgeBinary();

/// The demo dataset (datasets/ycb-boxes' output: <object>/labels/, dataset/): $GF_DEMO_DATASET, else
/// datasets/ycb-boxes/out in the source tree (`make demo` builds it), else the build folder's
/// demo_dataset (`make test` builds it).
std::filesystem::path DemoDataset();

/// Process CPU time (s): with other work on the machine, wall-clock rates understate what is measured.
double CpuSeconds();

struct BenchContext {
  std::string work_dir;  ///< scratch folder for inputs and outputs (removed afterwards unless --keep)
  int threads = 0;
  bool quick = false;  ///< --quick: smaller sizes, for smoke-testing the benchmarks themselves
};

struct Benchmark {
  std::string name;
  std::string help;
  std::function<bool(const BenchContext&)> run;
};

struct RegisterBench {
  explicit RegisterBench(Benchmark bench);
};
const std::vector<Benchmark>& Benchmarks();

/// Prints "  <name>: <value> <unit>  (target <op> <target>: ok|MISSED)" and returns whether met.
bool ReportFigure(const std::string& name, double value, const std::string& unit, const std::string& op,
                  double target);
/// Prints an informational figure with no target.
void ReportFigure(const std::string& name, double value, const std::string& unit);

}  // namespace gf::bench

#define GF_BENCH_CONCAT2(a, b) a##b
#define GF_BENCH_CONCAT(a, b) GF_BENCH_CONCAT2(a, b)
#define GF_REGISTER_BENCH(name, help, fn) \
  static ::gf::bench::RegisterBench GF_BENCH_CONCAT(gf_bench_, __LINE__)({name, help, fn})
