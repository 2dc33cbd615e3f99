#include "core/json_io.h"

#include <cmath>
#include <fstream>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"

namespace gf {

namespace {

// A value as an error message shows it: its JSON, cut short.
std::string Shown(const nlohmann::json& v) {
  std::string s = v.dump();
  return s.size() <= 40 ? s : s.substr(0, 37) + "...";
}

int WholeInt(const nlohmann::json& v, const std::string& what) {
  if (v.is_number_integer()) {
    if (v.is_number_unsigned() ? v.get<uint64_t>() <= uint64_t(std::numeric_limits<int>::max())
                               : v.get<int64_t>() >= std::numeric_limits<int>::min() &&
                                     v.get<int64_t>() <= std::numeric_limits<int>::max())
      return int(v.get<int64_t>());
  } else if (v.is_number_float()) {
    const double x = v.get<double>();
    if (x == std::floor(x) && x >= std::numeric_limits<int>::min() && x <= std::numeric_limits<int>::max())
      return int(x);
  }
  throw ValueError("'" + what + "' must be a whole number within +-2^31, not " + Shown(v));
}

}  // namespace

int JsonInt(const nlohmann::json& j, const char* key) { return WholeInt(j.at(key), key); }

int JsonIntOr(const nlohmann::json& j, const char* key, int fallback) {
  return j.is_object() && j.contains(key) ? WholeInt(j.at(key), key) : fallback;
}

std::vector<int> JsonInts(const nlohmann::json& j, const char* key) {
  const nlohmann::json& list = j.at(key);
  if (!list.is_array()) throw ValueError("'" + std::string(key) + "' must be a list of whole numbers, not " + Shown(list));
  std::vector<int> out;
  for (size_t i = 0; i < list.size(); ++i) out.push_back(WholeInt(list[i], std::string(key) + "[" + std::to_string(i) + "]"));
  return out;
}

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
