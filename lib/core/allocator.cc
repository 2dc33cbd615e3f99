#include "core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace gf {

void KeepFreedFrameMemory() {
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  // Fixed values also switch off glibc's dynamic threshold, which would otherwise settle per process.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
}

}  // namespace gf
