// graspforge: one binary, one subcommand per stage (DESIGN.md "The command line").
#include <cstdio>
#include <exception>

#include "cli.h"
#include "core/allocator.h"
#include "core/error.h"

int main(int argc, char** argv) {
  gf::KeepFreedFrameMemory();
  CLI::App app{"graspforge: RGB-D turntable captures to grasp-training datasets, and end-to-end "
               "validation of grasp networks"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  gf::cli::CommonFlags common;
  std::function<int()> run;
  for (const auto& command : gf::cli::Commands()) {
    CLI::App* sub = app.add_subcommand(command.name, command.help);
    auto runner = command.setup(sub, &common);
    sub->callback([&run, runner] { run = runner; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    return run ? run() : 2;
  } catch (const CLI::ValidationError& e) {
    std::fprintf(stderr, "graspforge: %s\n", e.what());
    return 2;
  } catch (const gf::Error& e) {
    std::fprintf(stderr, "graspforge: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspforge: error: %s\n", e.what());
    return 1;
  }
}
