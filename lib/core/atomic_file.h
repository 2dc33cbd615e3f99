// Outputs appear complete or not at all: everything is written under a temporary name in the same
// folder and renamed into place, so an interrupted or failed run never leaves a half-written file and
// never destroys what an earlier run wrote.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace gf {

/// Writes `bytes` to `path` atomically, creating parent folders. @throws Error on I/O failure.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

/// Calls `write(tmp)` to produce a file at the temporary path `tmp` (same folder and extension as
/// `path`, so writers that pick a format from the extension still work), then renames it onto `path`.
/// If `write` throws or leaves no file, the temporary is removed and `path` is untouched.
void WriteAtomic(const std::filesystem::path& path,
                 const std::function<void(const std::filesystem::path& tmp)>& write);

/// A folder built under a temporary sibling name (`.<name>.partial-<pid>`) and moved into place by
/// Commit(). An existing folder at the target is replaced only at Commit(), so a failed run leaves the
/// previous output intact. Without Commit() the partial folder is removed on destruction.
class StagingDir {
 public:
  explicit StagingDir(std::filesystem::path target);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  /// Where to write the contents now.
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace gf
