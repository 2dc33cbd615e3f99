#include "testing/peak_memory.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <fstream>
#include <string>

namespace gf::testing {

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kb = 0;
      status >> kb;
      return kb / 1024.0;
    }
    status.ignore(1 << 12, '\n');
  }
  return 0;
}

bool ResetPeakRss() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.close();
  return static_cast<bool>(clear);
}

namespace {
std::string ShellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

MeasuredRun RunMeasured(const std::string& command_line, const std::filesystem::path& log) {
  // A forked child's ru_maxrss starts at its parent's resident set (Linux keeps the high-water mark
  // across exec), so a big caller would be measured too: GNU time, small itself, forks the command
  // and reports that child's own peak. Without it, ru_maxrss is the bound.
  const std::filesystem::path peak_file = log.string() + ".peak";
  const bool gnu_time = ::access("/usr/bin/time", X_OK) == 0;
  const std::string cmd = (gnu_time ? "/usr/bin/time -f %M -o " + ShellQuoted(peak_file.string()) + " /bin/sh -c " +
                                          ShellQuoted("exec " + command_line)
                                    : command_line) +
                          " > " + ShellQuoted(log.string()) + " 2>&1";
  MeasuredRun r;
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  if (pid < 0) return r;
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  struct rusage ru {};
  while (::wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peak_mb = ru.ru_maxrss / 1024.0;
  if (gnu_time) {
    // GNU time's output file ends with %M (kB); a command killed by a signal adds a line before it.
    std::ifstream in(peak_file);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    try {
      r.peak_mb = std::stod(last) / 1024.0;
    } catch (...) {
    }
    std::error_code ec;
    std::filesystem::remove(peak_file, ec);
  }
  return r;
}

}  // namespace gf::testing
