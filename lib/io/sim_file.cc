#include "io/sim_file.h"

#include <charconv>
#include <cmath>
#include <cstdint>

#include "core/error.h"
#include "core/json_io.h"

namespace gf {
namespace {

// settings.options holds each option as its YAML text ("0.8"); the figures sim.json computes are numbers.
double NumberFrom(const nlohmann::json& v, const char* key) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    double x = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec == std::errc() && end == s.data() + s.size()) return x;
  }
  throw ValueError(std::string(key) + ": not a number: " + v.dump());
}

}  // namespace

size_t SimFile::successes() const {
  size_t n = 0;
  for (const auto& r : results) n += r.success;
  return n;
}

SimFile ReadSimFile(const std::filesystem::path& file, std::optional<size_t> expected_results) {
  const nlohmann::json j = ReadJsonFile(file);
  SimFile s;
  WithJsonErrors(file, [&] {
    const auto& results = j.at("results");
    if (!results.is_array()) throw ValueError("results: not an array");
    if (expected_results && results.size() != *expected_results)
      throw ValueError("results: " + std::to_string(results.size()) + " results for " +
                       std::to_string(*expected_results) + " grasps");
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      const std::string at = "results[" + std::to_string(i) + "]";
      if (!r.is_object()) throw ValueError(at + ": not an object");
      const auto& index = r.at("index");
      if (!index.is_number_integer() || index.get<int64_t>() != static_cast<int64_t>(i))
        throw ValueError(at + ".index: " + index.dump() + ", results must be in grasp order");
      const auto& ok = r.at("success");
      if (!ok.is_boolean()) throw ValueError(at + ".success: not a boolean");
      SimResultRecord rec;
      rec.success = ok.get<bool>();
      if (const auto it = r.find("reason"); it != r.end()) {
        if (!it->is_string()) throw ValueError(at + ".reason: not a string");
        rec.reason = it->get<std::string>();
      }
      s.results.push_back(std::move(rec));
    }
    if (!j.contains("settings")) return 0;
    const auto& settings = j.at("settings");
    SimSettings t;
    t.gripper = settings.at("gripper").get<std::string>();
    t.mass_kg = NumberFrom(settings.at("mass_kg"), "settings.mass_kg");
    if (!(std::isfinite(t.mass_kg) && t.mass_kg > 0)) throw ValueError("settings.mass_kg: must be a positive number");
    t.object_friction = NumberFrom(settings.at("options").at("object_friction"), "settings.options.object_friction");
    if (!(std::isfinite(t.object_friction) && t.object_friction >= 0))
      throw ValueError("settings.options.object_friction: must be a non-negative number");
    s.settings = t;
    return 0;
  });
  return s;
}

}  // namespace gf
