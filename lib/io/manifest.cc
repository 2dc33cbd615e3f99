#include "io/manifest.h"

#include <fstream>
#include <string>

#include "core/error.h"

namespace gf {

std::vector<nlohmann::json> ReadManifest(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "missing manifest");
  std::vector<nlohmann::json> out;
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::exception&) {
      throw InputError(file, "line " + std::to_string(n) + " is not JSON");
    }
    if (!out.back().is_object() || !out.back().contains("id"))
      throw InputError(file, "line " + std::to_string(n) + " is not a sample (no id)");
  }
  return out;
}

}  // namespace gf
