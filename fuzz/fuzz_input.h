// libFuzzer harnesses (fuzz/README.md): the fuzzer's bytes become a file that the CLI's own loading
// function reads. An input passes when it loads or throws a gf::Error; any other exception escapes
// LLVMFuzzerTestOneInput (std::terminate, a finding), as does every crash and sanitizer report.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/camera.h"
#include "core/error.h"

namespace gf::fuzz {

/// A folder of this process for the harness's files (the loaders read paths, not bytes).
inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("gf-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes the input as `WorkDir()/name`, replacing the previous one.
inline std::filesystem::path WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const auto file = WorkDir() / name;
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                              static_cast<std::streamsize>(size));
  return file;
}

/// The camera the image harnesses' seeds are made for (32 x 24), so decoding gets past the size check.
inline PinholeCamera SeedCamera() {
  PinholeCamera camera;
  camera.width = 32;
  camera.height = 24;
  camera.fx = camera.fy = 30;
  camera.cx = 15.5;
  camera.cy = 11.5;
  return camera;
}

/// Runs `load` on the input written as `name`; our typed errors are the expected outcome of bad input.
template <class Load>
int LoadOrTypedError(const uint8_t* data, size_t size, const std::string& name, Load&& load) {
  const auto file = WriteInput(data, size, name);
  try {
    load(file);
  } catch (const gf::Error&) {
  }
  return 0;
}

}  // namespace gf::fuzz
