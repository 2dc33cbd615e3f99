#include "core/atomic_file.h"

#include <fcntl.h>  // AT_FDCWD
#include <stdio.h>  // renameat2, RENAME_EXCHANGE, RENAME_NOREPLACE (glibc >= 2.28)
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

// This process's temporaries that are still being written: a sweep must not take them for the
// leftovers of an earlier, killed process that had the same pid.
class LiveTemporaries {
 public:
  void Add(const fs::path& p) {
    std::lock_guard<std::mutex> lock(mu_);
    live_.insert(p.lexically_normal().string());
  }
  void Remove(const fs::path& p) {
    std::lock_guard<std::mutex> lock(mu_);
    live_.erase(p.lexically_normal().string());
  }
  bool Contains(const fs::path& p) {
    std::lock_guard<std::mutex> lock(mu_);
    return live_.count(p.lexically_normal().string()) > 0;
  }
  // True the first time a folder is named: sweeping once per folder and process keeps a stage that
  // writes thousands of files into one folder from listing it thousands of times.
  bool FirstVisit(const fs::path& folder) {
    std::lock_guard<std::mutex> lock(mu_);
    return swept_.insert(folder.lexically_normal().string()).second;
  }

 private:
  std::mutex mu_;
  std::set<std::string> live_, swept_;
};

LiveTemporaries& Live() {
  static LiveTemporaries* live = new LiveTemporaries;  // never destroyed: used from static destructors
  return *live;
}

fs::path TempSibling(const fs::path& path, const char* tag) {
  static std::atomic<unsigned> counter{0};
  const std::string unique = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path tmp = path.parent_path() /
                       ("." + path.stem().string() + "." + tag + "-" + unique + path.extension().string());
  Live().Add(tmp);
  return tmp;
}

void EnsureParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw Error(parent.string() + ": cannot create folder: " + ec.message());
}

void SweepOnce(const fs::path& folder) {
  const fs::path dir = folder.empty() ? fs::path(".") : folder;
  if (Live().FirstVisit(fs::absolute(dir))) SweepStaleStaging(dir);
}

/// The pid in a temporary's name, if `name` is one (TempSibling's pattern).
std::optional<pid_t> TemporaryOwner(const std::string& name) {
  static const std::regex kPattern(R"(^\..*\.(tmp|partial|old)-([0-9]{1,9})-[0-9]+(\.[^.]*)?$)");
  std::smatch m;
  if (!std::regex_match(name, m, kPattern)) return std::nullopt;
  return static_cast<pid_t>(std::stol(m[2].str()));
}

std::string ExecutableOf(const std::string& proc_dir, std::error_code* ec) {
  fs::path exe = fs::read_symlink(proc_dir + "/exe", *ec);
  std::string s = exe.string();
  const std::string deleted = " (deleted)";  // the binary was rebuilt while the process ran
  if (s.size() > deleted.size() && s.compare(s.size() - deleted.size(), deleted.size(), deleted) == 0)
    s.resize(s.size() - deleted.size());
  return fs::path(s).filename().string();
}

/// When the process started (wall clock), from /proc/<pid>/stat's start time in clock ticks since boot.
std::optional<std::chrono::system_clock::time_point> ProcessStart(const std::string& proc_dir) {
  std::ifstream stat_file(proc_dir + "/stat");
  std::string stat((std::istreambuf_iterator<char>(stat_file)), std::istreambuf_iterator<char>());
  const size_t close = stat.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return std::nullopt;
  std::istringstream fields(stat.substr(close + 1));
  std::string field;
  for (int i = 3; i <= 22 && (fields >> field); ++i)  // field 22 is starttime
    if (i == 22) {
      std::ifstream boot("/proc/stat");
      std::string key;
      long long btime = -1;
      while (boot >> key)
        if (key == "btime" && (boot >> btime)) break;
      if (btime < 0) return std::nullopt;
      const double seconds = btime + std::stod(field) / static_cast<double>(::sysconf(_SC_CLK_TCK));
      return std::chrono::system_clock::time_point(
          std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::duration<double>(seconds)));
    }
  return std::nullopt;
}

bool WriterMayBeAlive(const fs::path& entry, pid_t pid) {
  if (pid == ::getpid()) return Live().Contains(entry);
  const std::string proc = "/proc/" + std::to_string(pid);
  std::error_code ec;
  if (!fs::exists(proc, ec)) return false;
  const std::string exe = ExecutableOf(proc, &ec);
  if (ec) return ec != std::errc::no_such_file_or_directory;  // unreadable: another user's; keep
  std::error_code self_ec;
  const std::string self = ExecutableOf("/proc/self", &self_ec);
  if (exe != "graspforge" && exe != self) return false;
  const auto start = ProcessStart(proc);
  const auto modified = fs::last_write_time(entry, ec);
  if (!start || ec) return true;
  // /proc/stat's boot time is whole seconds: allow for it.
  const auto modified_sys = std::chrono::time_point_cast<std::chrono::system_clock::duration>(
      modified - fs::file_time_type::clock::now() + std::chrono::system_clock::now());
  return *start <= modified_sys + std::chrono::seconds(2);
}

void ReplaceByTwoRenames(const fs::path& staging, const fs::path& target) {
  // The previous folder is moved aside and removed before the new one moves in; another writer may put
  // its folder in place in between, so this retries until its own rename succeeds.
  for (int attempt = 0;; ++attempt) {
    std::error_code ec;
    if (fs::exists(target, ec)) {
      const fs::path old = TempSibling(target, "old");
      fs::rename(target, old, ec);
      if (!ec) fs::remove_all(old, ec);
      Live().Remove(old);
    }
    fs::rename(staging, target, ec);
    if (!ec) return;
    if (attempt >= 100 || (ec != std::errc::directory_not_empty && ec != std::errc::file_exists))
      throw Error(target.string() + ": cannot move output into place: " + ec.message());
  }
}

}  // namespace

size_t SweepStaleStaging(const fs::path& folder) {
  std::error_code ec;
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path entry = it->path();
    const auto pid = TemporaryOwner(entry.filename().string());
    if (pid && !WriterMayBeAlive(entry, *pid)) stale.push_back(entry);
  }
  size_t removed = 0;
  for (const fs::path& p : stale) {
    std::error_code rm;
    if (fs::remove_all(p, rm) > 0 && !rm) ++removed;
  }
  return removed;
}

void WriteAtomic(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  EnsureParent(path);
  SweepOnce(path.parent_path());
  const fs::path tmp = TempSibling(path, "tmp");
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    Live().Remove(tmp);
    throw;
  }
  std::error_code ec;
  if (!fs::exists(tmp, ec)) {
    Live().Remove(tmp);
    throw Error(path.string() + ": writer produced no file");
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code rm;
    fs::remove(tmp, rm);
  }
  Live().Remove(tmp);
  if (ec) throw Error(path.string() + ": cannot move into place: " + ec.message());
}

void WriteFileAtomic(const fs::path& path, std::string_view bytes) {
  WriteAtomic(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw Error(path.string() + ": write failed");
  });
}

StagingDir::StagingDir(fs::path target) : target_(std::move(target)) {
  if (target_.filename().empty()) target_ = target_.parent_path();  // "dir/" -> "dir"
  EnsureParent(target_);
  SweepOnce(target_.parent_path());
  staging_ = TempSibling(target_, "partial");
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) {
    Live().Remove(staging_);
    throw Error(staging_.string() + ": cannot create folder: " + ec.message());
  }
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
  Live().Remove(staging_);
}

void StagingDir::Commit() {
  // Swapped in, not removed and renamed: a complete target stays in place until the new one takes its
  // name in the same step, so a reader, a concurrent writer or a kill never finds it missing. The
  // previous folder then lies under the staging name, a temporary like any other.
  bool swapped = false;
  for (int attempt = 0;; ++attempt) {
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_NOREPLACE) == 0) break;
    int err = errno;
    if (err == EEXIST) {
      if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
        swapped = true;
        break;
      }
      err = errno;
      if (err == ENOENT && attempt < 100) continue;  // the target was removed between the two calls
    }
    if (err == EINVAL || err == ENOSYS || err == ENOTSUP) {  // a file system without renameat2 (NFS)
      ReplaceByTwoRenames(staging_, target_);
      break;
    }
    throw Error(target_.string() + ": cannot move output into place: " + std::strerror(err));
  }
  committed_ = true;
  if (swapped) {
    std::error_code ec;
    fs::remove_all(staging_, ec);  // the previous output; a kill here leaves it to the next sweep
  }
  Live().Remove(staging_);
}

}  // namespace gf
