#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>

#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

fs::path TempSibling(const fs::path& path, const char* tag) {
  static std::atomic<unsigned> counter{0};
  const std::string unique = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return path.parent_path() /
         ("." + path.stem().string() + "." + tag + "-" + unique + path.extension().string());
}

void EnsureParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw Error(parent.string() + ": cannot create folder: " + ec.message());
}

}  // namespace

void WriteAtomic(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  EnsureParent(path);
  const fs::path tmp = TempSibling(path, "tmp");
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (!fs::exists(tmp, ec)) throw Error(path.string() + ": writer produced no file");
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string() + ": cannot move into place: " + ec.message());
  }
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
  staging_ = TempSibling(target_, "partial");
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw Error(staging_.string() + ": cannot create folder: " + ec.message());
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagingDir::Commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_, ec)) {
    old = TempSibling(target_, "old");
    fs::rename(target_, old, ec);
    if (ec) throw Error(target_.string() + ": cannot replace existing output: " + ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_, ec);
    throw Error(target_.string() + ": cannot move output into place: " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace gf
