// The command contract (DESIGN.md): --help everywhere, exit 2 for a bad command line.
#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>

#include "testing/run_graspforge.h"

namespace {

struct RunResult {
  int code;
  std::string out;  ///< stdout, then stderr
};

RunResult Graspforge(const std::string& args) {
  const gf::testing::CliResult r = gf::testing::RunGraspforge(args);
  return {r.code, r.out + r.err};
}

}  // namespace

TEST(Cli, HelpListsSubcommandsAndEachHasHelp) {
  const RunResult help = Graspforge("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("bench"), std::string::npos);
  // Every listed subcommand answers --help with exit 0.
  const auto start = help.out.find("Subcommands:");
  ASSERT_NE(start, std::string::npos);
  std::istringstream lines(help.out.substr(start));
  std::string line;
  std::getline(lines, line);
  std::set<std::string> listed;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (!(words >> name)) continue;
    listed.insert(name);
    const RunResult sub = Graspforge(name + " --help");
    EXPECT_EQ(sub.code, 0) << name;
    EXPECT_NE(sub.out.find("Usage"), std::string::npos) << name;
  }
  // Exactly the commands this build registers (tools/CMakeLists.txt: bench + every cmd_<name>.cc).
  std::set<std::string> expected;
  std::istringstream names(GF_EXPECTED_COMMANDS);
  for (std::string name; names >> name;) expected.insert(name);
  ASSERT_GE(expected.size(), 2u);
  EXPECT_EQ(listed, expected);
}

TEST(Cli, BadCommandLineExitsTwo) {
  EXPECT_EQ(Graspforge("no-such-command").code, 2);
  EXPECT_EQ(Graspforge("").code, 2);
  EXPECT_EQ(Graspforge("bench --no-such-flag").code, 2);
  EXPECT_EQ(Graspforge("bench no-such-benchmark").code, 2);
}
