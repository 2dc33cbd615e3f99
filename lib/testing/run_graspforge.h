// Runs the real `graspforge` command, as end-to-end tests do (STYLE.md practice 8).
#pragma once

#include <filesystem>
#include <string>

namespace gf::testing {

/// The graspforge binary of this build (build/bin/graspforge).
std::filesystem::path GraspforgeBinary();

struct CliResult {
  int code = -1;    ///< the exit status; -1 when the command did not exit normally
  std::string out;  ///< what it wrote to stdout
  std::string err;  ///< what it wrote to stderr
};

/// Runs `graspforge <args>` through the shell (`args` as typed on a command line, quoted as needed)
/// and waits for it; stdout and stderr are captured, never shown.
CliResult RunGraspforge(const std::string& args);

/// Runs `command_line` through the shell (a helper script, an independent reader) and waits for it;
/// stdout and stderr together in `out` (in the order written), `err` empty.
CliResult RunShell(const std::string& command_line);

/// The bad-input contract (docs/formats.md) as test expectations: `r` exited 3 with a message (stdout
/// or stderr) holding `named` (the file) and `reason` (the key or why), and nothing was written at `out`.
void ExpectBadInputRefused(const CliResult& r, const std::string& named, const std::string& reason,
                           const std::filesystem::path& out);

}  // namespace gf::testing
