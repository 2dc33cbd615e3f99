#include "core/json_io.h"

#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace gf {

nlohmann::json ReadJsonFile(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number beyond double (1e999, how JSON writers spell infinity).
    std::string what = e.what();
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw InputError(file, "not valid JSON: " + what);
  }
}

void WriteJsonFile(const std::filesystem::path& file, const nlohmann::json& j) {
  WriteFileAtomic(file, j.dump(1) + "\n");
}

}  // namespace gf
