// Paths that one output records to another file (labels.json's capture, sim.json's mesh...) are stored
// relative to the folder of the file that holds them, so that a dataset can be moved or copied whole and
// the same recipe run in two folders writes the same bytes. Readers resolve them against that folder and
// still accept the absolute paths that older outputs hold.
#pragma once

#include <filesystem>
#include <string>

namespace gf {

/// `target` as `holder_file` (the file that will hold the path, at its final location, not a staging
/// name) should record it: relative to holder_file's folder, '/'-separated ("../capture"); "." for the
/// folder itself. Falls back to the absolute path when no relative one exists (another root).
inline std::string PathRelativeToHolder(const std::filesystem::path& target,
                                        const std::filesystem::path& holder_file) {
  namespace fs = std::filesystem;
  fs::path to = fs::absolute(target).lexically_normal();
  if (to.filename().empty() && to.has_relative_path()) to = to.parent_path();  // "capture/" -> "capture"
  const fs::path from = fs::absolute(holder_file).lexically_normal().parent_path();
  const fs::path rel = to.lexically_relative(from);
  if (rel.empty()) return to.generic_string();
  return rel.generic_string();
}

/// A path that `holder_file` records, as a usable path: relative ones joined to holder_file's folder,
/// absolute ones (from outputs written before paths were relative) as they are.
inline std::filesystem::path ResolveStoredPath(const std::string& stored,
                                               const std::filesystem::path& holder_file) {
  namespace fs = std::filesystem;
  const fs::path p(stored);
  if (stored.empty() || p.is_absolute()) return p;
  return (holder_file.parent_path() / p).lexically_normal();
}

}  // namespace gf
