#include "testing/temp_dir.h"

#include <unistd.h>

namespace fs = std::filesystem;

namespace gf::testing {

fs::path TempRoot() { return fs::temp_directory_path() / ("graspforge_test_" + std::to_string(::getpid())); }

fs::path TempDir(const std::string& name) {
  const fs::path d = TempRoot() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace gf::testing
