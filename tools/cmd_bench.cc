// `graspforge bench [args]`: the benchmarks live in their own binary, graspforge-bench (bench/), built
// beside graspforge; this command runs it from the running binary's folder with the same arguments
// (--help included), so the subcommand keeps its contract while no benchmark is linked into graspforge.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "cli.h"

namespace fs = std::filesystem;

namespace gf::cli {
namespace {

std::function<int()> Setup(CLI::App* app, CommonFlags* /*common*/) {
  // Every argument, the first unknown one and all after it, is graspforge-bench's; so is --help.
  app->prefix_command();
  app->set_help_flag();
  return [app]() -> int {
    std::error_code ec;
    const fs::path bench = fs::read_symlink("/proc/self/exe", ec).parent_path() / "graspforge-bench";
    if (ec || !fs::is_regular_file(bench)) {
      std::fprintf(stderr, "graspforge bench: %s is missing (build the graspforge-bench target)\n",
                   bench.string().c_str());
      return 3;
    }
    std::vector<std::string> args = app->remaining();
    std::vector<char*> argv;
    std::string argv0 = bench.string();
    argv.push_back(argv0.data());
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::fflush(stdout);
    std::fflush(stderr);
    ::execv(argv0.c_str(), argv.data());
    std::fprintf(stderr, "graspforge bench: cannot run %s: %s\n", argv0.c_str(), std::strerror(errno));
    return 3;
  };
}

}  // namespace

GF_REGISTER_COMMAND("bench", "run the benchmarks (graspforge-bench) and print their figures against the targets",
                    Setup);

}  // namespace gf::cli
