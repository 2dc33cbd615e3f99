// Scratch folders for tests: one root per test process, one fresh folder per name under it.
#pragma once

#include <filesystem>
#include <string>

namespace gf::testing {

/// The scratch root of this process: <system temp>/graspforge_test_<pid> (not created here).
std::filesystem::path TempRoot();

/// An empty folder TempRoot()/<name>, created afresh (whatever it held before is removed).
std::filesystem::path TempDir(const std::string& name);

/// The bytes of `file`, for comparing outputs ("" when it cannot be read).
std::string FileBytes(const std::filesystem::path& file);

}  // namespace gf::testing
