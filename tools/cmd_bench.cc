#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bench.h"
#include "cli.h"

namespace fs = std::filesystem;

namespace gf::cli {

namespace {
std::vector<Benchmark>& BenchTable() {
  static std::vector<Benchmark> table;
  return table;
}
}  // namespace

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

namespace {

struct BenchFlags {
  std::vector<std::string> names;
  std::string work_dir;
  bool keep = false;
  bool quick = false;
  bool list = false;
};

std::function<int()> Setup(CLI::App* app, CommonFlags* common) {
  auto flags = std::make_shared<BenchFlags>();
  app->add_option("names", flags->names, "benchmarks to run (default: all); see --list");
  app->add_option("--work", flags->work_dir, "scratch folder (default: a temporary one)");
  app->add_flag("--keep", flags->keep, "keep the scratch folder");
  app->add_flag("--quick", flags->quick, "small sizes, to check that the benchmarks run");
  app->add_flag("--list", flags->list, "list the benchmarks and exit");
  app->add_option("--threads", common->threads, "worker threads (0 = all cores)");
  return [flags, common]() -> int {
    if (flags->list) {
      for (const auto& b : Benchmarks()) std::printf("%-24s %s\n", b.name.c_str(), b.help.c_str());
      return 0;
    }
    for (const auto& n : flags->names) {
      if (std::none_of(Benchmarks().begin(), Benchmarks().end(),
                       [&](const Benchmark& b) { return b.name == n; })) {
        std::fprintf(stderr, "graspforge bench: no benchmark '%s' (see --list)\n", n.c_str());
        return 2;
      }
    }
    BenchContext ctx;
    ctx.threads = common->threads;
    ctx.quick = flags->quick;
    ctx.work_dir = flags->work_dir.empty()
                       ? (fs::temp_directory_path() / ("graspforge-bench-" + std::to_string(::getpid()))).string()
                       : flags->work_dir;
    int missed = 0;
    for (const auto& b : Benchmarks()) {
      if (!flags->names.empty() &&
          std::find(flags->names.begin(), flags->names.end(), b.name) == flags->names.end())
        continue;
      const fs::path dir = fs::path(ctx.work_dir) / b.name;
      fs::create_directories(dir);
      BenchContext c = ctx;
      c.work_dir = dir.string();
      std::printf("%s: %s\n", b.name.c_str(), b.help.c_str());
      std::fflush(stdout);
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = b.run(c);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("  (%.1f s, %s)\n", s, ok ? "all targets met" : "some targets MISSED");
      missed += ok ? 0 : 1;
    }
    if (!flags->keep && flags->work_dir.empty()) fs::remove_all(ctx.work_dir);
    std::printf("bench: %d benchmark(s) missed a target\n", missed);
    return 0;
  };
}

}  // namespace

GF_REGISTER_COMMAND("bench", "run the benchmarks and print their figures against the targets", Setup);

}  // namespace gf::cli
