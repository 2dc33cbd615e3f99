// JSON files: strict reading with errors naming the file, atomic writing.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

namespace gf {

/// @throws InputError when the file is missing or not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);

/// Pretty-printed (indent 1) JSON, written atomically.
void WriteJsonFile(const std::filesystem::path& file, const nlohmann::json& j);

/// `j[key]` as an int: a JSON number with a whole value within int's range (640 and 640.0 alike).
/// nlohmann's get<int> casts a float as it is, which is undefined behaviour out of range (a capture's
/// height of 7.8e33 did it, fuzz/README.md). @throws nlohmann's out_of_range when the key is missing,
/// ValueError naming the key otherwise.
int JsonInt(const nlohmann::json& j, const char* key);
/// The same, `fallback` when `j` has no `key`.
int JsonIntOr(const nlohmann::json& j, const char* key, int fallback);
/// `j[key]` as a list of ints, each as JsonInt's.
std::vector<int> JsonInts(const nlohmann::json& j, const char* key);

/// Throws InputError(file, "<what>: <message>") for nlohmann exceptions raised by `fn`, so a missing
/// key or wrong type in a user file gets a one-line error naming that file.
template <class Fn>
auto WithJsonErrors(const std::filesystem::path& file, Fn&& fn) -> decltype(fn());

}  // namespace gf

#include "core/error.h"

namespace gf {
template <class Fn>
auto WithJsonErrors(const std::filesystem::path& file, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    if (auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw InputError(file, what);
  } catch (const ValueError& e) {
    throw InputError(file, e.what());
  }
}
}  // namespace gf
