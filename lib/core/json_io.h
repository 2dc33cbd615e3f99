// JSON files: strict reading with errors naming the file, atomic writing.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

namespace gf {

/// @throws InputError when the file is missing or not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);

/// Pretty-printed (indent 1) JSON, written atomically.
void WriteJsonFile(const std::filesystem::path& file, const nlohmann::json& j);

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
