// The graspforge command table and the helpers every subcommand shares. A command is a function
// that fills its options from --config, named flags and --set, validates them, calls the library and
// returns an exit code; errors propagate as gf::Error and are turned into one line by main().
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/progress.h"

namespace gf::cli {

/// Flags every command takes (DESIGN.md).
struct CommonFlags {
  std::string config;  ///< --config FILE.yaml: the stage's options
  uint64_t seed = 0;   ///< --seed N
  int threads = 0;     ///< --threads N (0 = all cores)
  bool quiet = false;  ///< --quiet: no progress bar
  std::vector<std::string> set;  ///< --set key=value (repeatable)
  std::map<std::string, std::string> flag_values;  ///< option key -> value from named flags
};

struct Command {
  std::string name;
  std::string help;
  /// Declares the subcommand's flags; returns the function run after parsing.
  std::function<std::function<int()>(CLI::App* app, CommonFlags* common)> setup;
};

/// Registers a command at static-initialisation time; the table is sorted by name.
struct Register {
  explicit Register(Command command);
};
const std::vector<Command>& Commands();

/// Adds --config, --seed, --threads, --quiet and --set.
void AddCommonFlags(CLI::App* app, CommonFlags* common);

/// Adds a flag that sets option `key` of an options struct; its help text and default come from the
/// struct's own documentation (`infos` from DescribeOptions).
void AddOptionFlag(CLI::App* app, CommonFlags* common, const std::string& flag, const std::string& key,
                   const std::vector<OptionInfo>& infos);

/// Adds every option of `infos` to the command's --help footer, so `--set` keys are discoverable, and
/// --print-defaults, which prints them as `key: value` lines and exits 0.
void DescribeOptionsInHelp(CLI::App* app, const std::vector<OptionInfo>& infos);

/// Applies --config, then named flags, then --set to `opts` (later wins).
template <class T>
void ResolveOptions(const CommonFlags& common, T* opts) {
  if (!common.config.empty()) ReadOptionsYaml(common.config, opts);
  std::map<std::string, std::string> kv = common.flag_values;
  for (const auto& s : common.set) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw CLI::ValidationError("--set", "expects key=value, got " + s);
    kv[s.substr(0, eq)] = s.substr(eq + 1);
  }
  ApplyOptionOverrides(kv, opts);
}

/// A thread-safe progress bar on stderr (nothing when quiet or when stderr is not a terminal and
/// the work is short); returns an empty function when quiet.
ProgressFn MakeProgressBar(bool quiet);

/// Writes `<dir>/<stage>.options.yaml` with the resolved options plus seed and threads.
void WriteResolvedOptions(const std::filesystem::path& dir, const std::string& stage,
                          const std::string& options_yaml, const CommonFlags& common);

}  // namespace gf::cli

#define GF_CLI_CONCAT2(a, b) a##b
#define GF_CLI_CONCAT(a, b) GF_CLI_CONCAT2(a, b)
/// GF_REGISTER_COMMAND(name, help, setup) in a tools/cmd_*.cc file.
#define GF_REGISTER_COMMAND(name, help, setup) \
  static ::gf::cli::Register GF_CLI_CONCAT(gf_command_, __LINE__)({name, help, setup})
