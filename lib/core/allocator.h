// Process-wide allocator settings for frame-by-frame work.
#pragma once

namespace gf {

/// Stages work image by image: each frame allocates and frees buffers of megabytes (a 1280x1024 RGB
/// image is 4 MB). glibc serves blocks that large with fresh mmap()s and returns them to the kernel
/// on free, so every frame pays the page faults of zeroing them again: measured, a third of
/// `import bigbird`'s time (61 -> 32 ms CPU a frame with this). Called once at the start of the
/// binaries: blocks up to 64 MB come from the heap, and up to 256 MB of freed heap stays mapped for
/// the next frame. Peak memory is unchanged (the same blocks are reused); idle memory stays higher.
void KeepFreedFrameMemory();

}  // namespace gf
