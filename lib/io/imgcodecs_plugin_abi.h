// The function of libgf_imgcodecs.so (imgcodecs_plugin.cc), declared once for both sides:
// image_decode.cc takes its type from here (GF_PLUGIN_FN, io/plugin.h).
#pragma once

#include <cstddef>
#include <opencv2/core.hpp>

#include "io/plugin.h"

/// `bytes` decoded by cv::imdecode with `imread_flags` into `out`. 0: decoded; 1: OpenCV gave an
/// empty image; 2: OpenCV threw, its message in `error` (at most `error_size` bytes, NUL-terminated).
GF_PLUGIN_EXPORT int gf_imgcodecs_decode(const unsigned char* bytes, size_t size, int imread_flags, cv::Mat* out,
                                         char* error, size_t error_size);
