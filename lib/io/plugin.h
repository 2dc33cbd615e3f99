// Libraries that only some commands need, kept out of graspforge's start: a plugin beside the
// executable (build/bin/), loaded with dlopen on first use. Each dependency linked into graspforge is
// loaded and relocated by every process before main, and the recipe's stages are nine processes an
// object: libopencv_imgcodecs cost each 0.11 s, libpcl_io (with VTK) 0.044 s.
#pragma once

/// A plugin's function: C linkage, visible to dlsym. Its declaration, shared by the plugin and its
/// caller (a `*_plugin_abi.h`), carries this too.
#define GF_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))

/// Function `fn` of plugin `library`, with the type of its declaration: a signature changed on one
/// side fails to compile instead of being called through the wrong type. decltype does not use the
/// declaration, so nothing on the caller's side needs to define it.
#define GF_PLUGIN_FN(library, fn, needed_for) \
  reinterpret_cast<decltype(&fn)>(::gf::PluginSymbol(library, #fn, needed_for))

namespace gf {

/// `symbol` of plugin `library` (a file name such as "libgf_pclio.so"), looked for beside the
/// executable, then on the dynamic loader's path. Loaded once; thread-safe. `needed_for` says what
/// it is for in the error. @throws Error naming the library when it cannot be loaded or lacks the symbol.
void* PluginSymbol(const char* library, const char* symbol, const char* needed_for);

}  // namespace gf
