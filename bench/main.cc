// graspforge-bench: runs the benchmarks (all, or those named) and prints their figures against the
// targets. Users run it as `graspforge bench [args]` (tools/cmd_bench.cc runs this binary with the same
// arguments) or `make bench`. Exit 1 when a benchmark misses a target (not with --quick, whose small
// sizes have no targets), 3 when one cannot run.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>

#include "bench.h"
#include "core/allocator.h"
#include "core/error.h"
#include "testing/peak_memory.h"

namespace fs = std::filesystem;

namespace gf::bench {
namespace {

struct BenchFlags {
  std::vector<std::string> names;
  std::string work_dir;
  bool keep = false;
  bool quick = false;
  bool list = false;
  int threads = 0;
};

int Run(const BenchFlags& flags) {
  if (flags.list) {
    for (const auto& b : Benchmarks()) std::printf("%-24s %s\n", b.name.c_str(), b.help.c_str());
    return 0;
  }
  for (const auto& n : flags.names) {
    if (std::none_of(Benchmarks().begin(), Benchmarks().end(), [&](const Benchmark& b) { return b.name == n; })) {
      std::fprintf(stderr, "graspforge bench: no benchmark '%s' (see --list)\n", n.c_str());
      return 2;
    }
  }
  BenchContext ctx;
  ctx.threads = flags.threads;
  ctx.quick = flags.quick;
  ctx.work_dir = flags.work_dir.empty()
                     ? (fs::temp_directory_path() / ("graspforge-bench-" + std::to_string(::getpid()))).string()
                     : flags.work_dir;
  int missed = 0, ran = 0;
  for (const auto& b : Benchmarks()) {
    if (!flags.names.empty() && std::find(flags.names.begin(), flags.names.end(), b.name) == flags.names.end())
      continue;
    const fs::path dir = fs::path(ctx.work_dir) / b.name;
    fs::create_directories(dir);
    BenchContext c = ctx;
    c.work_dir = dir.string();
    std::printf("%s: %s\n", b.name.c_str(), b.help.c_str());
    std::fflush(stdout);
    // Each benchmark's own peak: the high-water mark restarts at what the earlier ones left resident.
    testing::ResetPeakRss();
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = b.run(c);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  (%.1f s, peak memory %.0f MB, %s)\n", s, testing::PeakRssMb(),
                flags.quick ? "quick: targets not judged" : ok ? "all targets met" : "some targets MISSED");
    missed += ok ? 0 : 1;
    ++ran;
  }
  if (!flags.keep && flags.work_dir.empty()) fs::remove_all(ctx.work_dir);
  // Targets are stated for the full sizes; --quick only shows that every benchmark runs, so its
  // figures are printed but not judged.
  if (flags.quick) {
    std::printf("bench --quick: %d benchmark(s) ran at small sizes (targets are judged at full size only)\n", ran);
    return 0;
  }
  std::printf("bench: %d of %d benchmark(s) missed a target\n", missed, ran);
  return missed ? 1 : 0;
}

}  // namespace
}  // namespace gf::bench

int main(int argc, char** argv) {
  gf::KeepFreedFrameMemory();
  CLI::App app{"run the benchmarks and print their figures against the targets", "graspforge bench"};
  gf::bench::BenchFlags flags;
  app.add_option("names", flags.names, "benchmarks to run (default: all); see --list");
  app.add_option("--work", flags.work_dir, "scratch folder (default: a temporary one)");
  app.add_flag("--keep", flags.keep, "keep the scratch folder");
  app.add_flag("--quick", flags.quick, "small sizes, to check that the benchmarks run");
  app.add_flag("--list", flags.list, "list the benchmarks and exit");
  app.add_option("--threads", flags.threads, "worker threads (0 = all cores)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return gf::bench::Run(flags);
  } catch (const gf::Error& e) {
    std::fprintf(stderr, "graspforge bench: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspforge bench: error: %s\n", e.what());
    return 1;
  }
}
