#include "cli.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <sstream>

#include "core/atomic_file.h"

namespace gf::cli {

namespace {
std::vector<Command>& Table() {
  static std::vector<Command> table;
  return table;
}
}  // namespace

Register::Register(Command command) { Table().push_back(std::move(command)); }

const std::vector<Command>& Commands() {
  auto& t = Table();
  std::sort(t.begin(), t.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  return t;
}

void AddCommonFlags(CLI::App* app, CommonFlags* c) {
  app->add_option("--config", c->config, "YAML file with this stage's options (as in <stage>.options.yaml)")
      ->check(CLI::ExistingFile);
  app->add_option("--seed", c->seed, "random seed; the same seed gives the same output")
      ->capture_default_str();
  app->add_option("--threads", c->threads, "worker threads (0 = all cores)")->capture_default_str();
  app->add_flag("--quiet", c->quiet, "no progress on stderr");
  app->add_option("--set", c->set, "override any option: --set key=value (repeatable; keys below)");
}

void AddOptionFlag(CLI::App* app, CommonFlags* c, const std::string& flag, const std::string& key,
                   const std::vector<OptionInfo>& infos) {
  auto it = std::find_if(infos.begin(), infos.end(), [&](const OptionInfo& i) { return i.key == key; });
  std::string help = it == infos.end() ? key : it->doc + " [default: " + it->value + "]";
  app->add_option_function<std::string>(
         flag, [c, key](const std::string& v) { c->flag_values[key] = v; }, help)
      ->type_name(it == infos.end() ? "VALUE" : "<" + it->type + ">");
}

void DescribeOptionsInHelp(CLI::App* app, const std::vector<OptionInfo>& infos) {
  std::ostringstream s;
  s << "\nOptions for --config / --set (key = default: meaning):\n";
  for (const auto& i : infos) s << "  " << i.key << " = " << i.value << ": " << i.doc << "\n";
  app->footer(s.str());
  // Machine-readable defaults, so that scripts (the training scripts' Naive baseline) read the runtime's
  // values instead of keeping copies. Runs at parse time, before required flags are checked.
  app->add_flag_callback(
         "--print-defaults",
         [infos] {
           for (const auto& i : infos) std::printf("%s: %s\n", i.key.c_str(), i.value.c_str());
           std::fflush(stdout);
           throw CLI::Success();
         },
         "print every option's default, one `key: value` a line (dotted keys as --set takes them), and exit")
      ->trigger_on_parse();
}

ProgressFn MakeProgressBar(bool quiet) {
  if (quiet) return {};
  struct State {
    std::mutex mutex;
    std::chrono::steady_clock::time_point last{};
    std::string what;
    bool tty = ::isatty(2);
  };
  auto state = std::make_shared<State>();
  return [state](size_t done, size_t total, const std::string& what) {
    std::lock_guard<std::mutex> lock(state->mutex);
    const auto now = std::chrono::steady_clock::now();
    const bool finished = done >= total;
    // Redraw at most 10 times a second; off a terminal, one line per 10% so logs stay short.
    if (state->tty) {
      if (!finished && what == state->what && now - state->last < std::chrono::milliseconds(100)) return;
      const int width = 30;
      const int filled = total ? static_cast<int>(width * done / total) : width;
      std::fprintf(stderr, "\r%-10s [%s%s] %zu/%zu", what.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, total);
      if (finished) std::fprintf(stderr, "\n");
    } else {
      const size_t step = std::max<size_t>(1, total / 10);
      if (!finished && done % step != 0) return;
      std::fprintf(stderr, "%s: %zu/%zu\n", what.c_str(), done, total);
    }
    std::fflush(stderr);
    state->last = now;
    state->what = what;
  };
}

void WriteResolvedOptions(const std::filesystem::path& dir, const std::string& stage,
                          const std::string& options_yaml, const CommonFlags& common) {
  std::ostringstream s;
  s << "# Resolved options of 'graspforge " << stage << "' (seed " << common.seed << ", threads "
    << common.threads << "); feed back with --config.\n"
    << options_yaml;
  WriteFileAtomic(dir / (stage + ".options.yaml"), s.str());
}

}  // namespace gf::cli
