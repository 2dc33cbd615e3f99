#include "io/image_decode.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>

#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

using DecodeFn = int (*)(const unsigned char*, size_t, int, cv::Mat*, char*, size_t);

constexpr const char* kPlugin = "libgf_imgcodecs.so";

// Beside the executable (build/bin/ holds graspforge, the tests and the plugin), else wherever the
// dynamic loader finds it (LD_LIBRARY_PATH), for other layouts.
DecodeFn LoadDecoder() {
  static std::once_flag once;
  static DecodeFn fn = nullptr;
  static std::string why;
  std::call_once(once, [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    void* handle = nullptr;
    if (!ec) handle = dlopen((exe.parent_path() / kPlugin).c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) handle = dlopen(kPlugin, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = dlerror();
      why = e ? e : "not found";
      return;
    }
    fn = reinterpret_cast<DecodeFn>(dlsym(handle, "gf_imgcodecs_decode"));
    if (!fn) why = std::string(kPlugin) + " has no gf_imgcodecs_decode";
  });
  if (!fn)
    throw Error(std::string("decoding this image needs OpenCV's codecs (") + kPlugin +
                ", built beside graspforge): " + why);
  return fn;
}

}  // namespace

cv::Mat DecodeWithOpenCv(std::string_view bytes, int imread_flags, std::string* error) {
  const DecodeFn decode = LoadDecoder();
  cv::Mat out;
  char message[512] = {0};
  const int code = decode(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), imread_flags, &out,
                          message, sizeof message);
  if (code != 0) out.release();
  if (error) *error = code == 2 ? message : "";
  return out;
}

}  // namespace gf
