#include "io/plugin.h"

#include <dlfcn.h>

#include <filesystem>
#include <map>
#include <mutex>
#include <string>

#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

void* PluginSymbol(const char* library, const char* symbol, const char* needed_for) {
  static std::mutex mutex;
  static std::map<std::string, void*> handles;  // never closed: the plugins live as long as the process
  std::lock_guard<std::mutex> lock(mutex);
  void*& handle = handles[library];
  std::string why;
  if (!handle) {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) handle = dlopen((exe.parent_path() / library).c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) handle = dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = dlerror();
      why = e ? e : "not found";
    }
  }
  void* fn = handle ? dlsym(handle, symbol) : nullptr;
  if (handle && !fn) why = std::string("no symbol ") + symbol;
  if (!fn)
    throw Error(std::string(needed_for) + " needs " + library + " (built beside graspforge): " + why);
  return fn;
}

}  // namespace gf
