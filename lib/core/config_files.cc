#include "core/config_files.h"

#include "core/error.h"

#ifndef GF_CONFIG_DIR
#define GF_CONFIG_DIR "configs"
#endif

namespace fs = std::filesystem;

namespace gf {

fs::path ConfigFilePath(const std::string& kind, const std::string& name) {
  return fs::path(GF_CONFIG_DIR) / kind / (name + ".yaml");
}

fs::path FindConfigFile(const std::string& kind, const std::string& name_or_path, const std::string& what) {
  const fs::path p(name_or_path);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p;
  const fs::path in_configs = ConfigFilePath(kind, name_or_path);
  if (fs::is_regular_file(in_configs, ec)) return in_configs;
  throw InputError(p, "no " + what + " file (nor " + in_configs.string() + ")");
}

}  // namespace gf
