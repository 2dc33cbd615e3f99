#include "testing/run_graspforge.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "testing/temp_dir.h"

namespace fs = std::filesystem;

namespace gf::testing {
fs::path GraspforgeBinary() { return GF_GRASPFORGE; }

CliResult RunGraspforge(const std::string& args) {
  static std::atomic<int> calls{0};
  const fs::path dir = TempRoot() / "cli";
  fs::create_directories(dir);
  const std::string stem = std::to_string(calls++);
  const fs::path out = dir / (stem + ".out"), err = dir / (stem + ".err");
  const std::string cmd = GraspforgeBinary().string() + " " + args + " > " + out.string() + " 2> " + err.string();
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = FileBytes(out);
  r.err = FileBytes(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

CliResult RunShell(const std::string& command_line) {
  CliResult r;
  FILE* p = popen((command_line + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

void ExpectBadInputRefused(const CliResult& r, const std::string& named, const std::string& reason,
                           const std::filesystem::path& out) {
  const std::string said = r.out + r.err;
  EXPECT_EQ(r.code, 3) << out << ": " << said;
  EXPECT_NE(said.find(named), std::string::npos) << "the message does not name '" << named << "': " << said;
  EXPECT_NE(said.find(reason), std::string::npos) << "the message does not say '" << reason << "': " << said;
  EXPECT_FALSE(std::filesystem::exists(out)) << out << " was written";
}

}  // namespace gf::testing
