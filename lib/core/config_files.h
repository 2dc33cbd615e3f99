// The configuration files shipped in configs/<kind>/<name>.yaml (grippers, objects, rigs, categories),
// found by name or taken as a path. The folder is the source tree's configs/ (GF_CONFIG_DIR, set for
// gf_core by CMake), else ./configs.
#pragma once

#include <filesystem>
#include <string>

namespace gf {

/// configs/<kind>/<name>.yaml, whether it exists or not.
std::filesystem::path ConfigFilePath(const std::string& kind, const std::string& name);

/// `name_or_path` when it is a file, else configs/<kind>/<name_or_path>.yaml when that is one.
/// @throws InputError naming `name_or_path` when neither is a file ("no <what> file (nor <path>)",
/// `what` e.g. "gripper").
std::filesystem::path FindConfigFile(const std::string& kind, const std::string& name_or_path,
                                     const std::string& what);

}  // namespace gf
