// Outputs appear complete or not at all: everything is written under a temporary name in the same
// folder and renamed into place, so an interrupted or failed run never leaves a half-written file
// under the output's own name.
//
// The temporary names are `.<stem>.<tag>-<pid>-<n><ext>` (tag `tmp` for files, `partial` for staged
// folders, `old` for a replaced folder being removed). A run killed with SIGKILL leaves them behind;
// the next write into the same folder removes those whose writer is gone (SweepStaleStaging), so a
// resumed run leaves none.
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

/// A folder built under a temporary sibling name (`.<name>.partial-<pid>-<n>`) and moved into place by
/// Commit(). An existing folder at the target is replaced only at Commit(), so a failed run leaves the
/// previous output intact. Without Commit() the partial folder is removed on destruction.
/// Commit() swaps the new folder with the previous one in one step (renameat2 RENAME_EXCHANGE), then
/// removes the previous one under the staging name. The target is never missing: a reader sees the old
/// or the new folder complete; a run killed during Commit() leaves one of them complete (the other is
/// a temporary that the next write into the parent folder sweeps); of two processes committing the
/// same target at once both succeed and the later one's folder stays, whole, never a mix of the two.
/// A lock file around the commit was the alternative: it would serialise the writers but add a file to
/// every output folder and still leave the target missing while the old folder is moved aside. On
/// file systems without renameat2 (some NFS) Commit() moves the previous folder aside first instead.
/// Adds files to a staged folder before its Commit() (a command's `<stage>.options.yaml`), so they
/// appear together with the rest of the folder or not at all.
using StagedFilesFn = std::function<void(const std::filesystem::path& staging_dir)>;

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

/// Removes every temporary entry in `folder` (see above) whose writer is gone: no process with its pid,
/// a process that is not graspforge (another program that got the pid), one that started after the
/// entry was last modified (a later graspforge that got the pid), or this process when the entry is not
/// one of its live temporaries. A live concurrent writer's entries are kept. WriteAtomic and StagingDir
/// call it for their folder (once per folder and process). Returns how many entries it removed.
size_t SweepStaleStaging(const std::filesystem::path& folder);

}  // namespace gf
