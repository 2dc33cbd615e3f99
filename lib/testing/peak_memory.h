// Peak memory, for the benchmarks (issue 16: peak memory beside the time) and the memory tests: of this
// process (/proc/self/status VmHWM) and of a command run as a child (wait4's ru_maxrss).
#pragma once

#include <filesystem>
#include <string>

namespace gf::testing {

/// This process's peak resident set so far (MB), /proc/self/status VmHWM; 0 when unreadable.
double PeakRssMb();

/// Restarts this process's peak at its current resident set (writes 5 to /proc/self/clear_refs), so
/// that PeakRssMb() next reports the peak of the work in between. False when the kernel refuses.
bool ResetPeakRss();

struct MeasuredRun {
  int code = -1;       ///< exit status; -1 when the command did not exit normally
  double seconds = 0;  ///< wall-clock time
  double peak_mb = 0;  ///< peak resident set of the command (MB)
};

/// Runs `command_line` through /bin/sh with stdout and stderr to `log`, and measures it (the peak
/// through GNU time when /usr/bin/time exists, which keeps this process out of the figure).
MeasuredRun RunMeasured(const std::string& command_line, const std::filesystem::path& log);

}  // namespace gf::testing
