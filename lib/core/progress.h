// Progress reporting, Open3D style: long work calls a callback; the library never prints. The CLI
// draws it as a progress bar on stderr (tools/cli.h).
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace gf {

/// Called with the items done so far, the total, and what is being done ("render", "fuse"...).
/// Implementations must be thread-safe: parallel stages call it from worker threads.
using ProgressFn = std::function<void(size_t done, size_t total, const std::string& what)>;

inline void Report(const ProgressFn& progress, size_t done, size_t total, const std::string& what) {
  if (progress) progress(done, total, what);
}

}  // namespace gf
