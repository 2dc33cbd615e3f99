// Libraries that only some commands need, kept out of graspforge's start: a plugin beside the
// executable (build/bin/), loaded with dlopen on first use. Each dependency linked into graspforge is
// loaded and relocated by every process before main, and the recipe's stages are nine processes an
// object: libopencv_imgcodecs cost each 0.11 s, libpcl_io (with VTK) 0.044 s.
#pragma once

namespace gf {

/// `symbol` of plugin `library` (a file name such as "libgf_pclio.so"), looked for beside the
/// executable, then on the dynamic loader's path. Loaded once; thread-safe. `needed_for` says what
/// it is for in the error. @throws Error naming the library when it cannot be loaded or lacks the symbol.
void* PluginSymbol(const char* library, const char* symbol, const char* needed_for);

}  // namespace gf
