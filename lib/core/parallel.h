// Parallel loops over independent items. Results must not depend on the thread count: each item
// derives its own Rng from (seed, item ids) and writes only its own slot.
#pragma once

#include <cstddef>
#include <functional>

namespace gf {

/// Runs fn(i) for i in [0, n) on up to `threads` threads (0 = all cores). Exceptions from fn are
/// rethrown on the calling thread (the first one raised).
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& fn);

}  // namespace gf
