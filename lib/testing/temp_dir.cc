#include "testing/temp_dir.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace gf::testing {

fs::path TempRoot() { return fs::temp_directory_path() / ("graspforge_test_" + std::to_string(::getpid())); }

fs::path TempDir(const std::string& name) {
  const fs::path d = TempRoot() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string FileBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace gf::testing
