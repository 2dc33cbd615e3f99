// libgf_imgcodecs.so: OpenCV's image decoders, loaded by gf_io only when an image needs them
// (io/image_decode.h). Linking libopencv_imgcodecs into graspforge cost every process 0.11 s before
// main (it brings 140 shared libraries: GDAL, GDCM, OpenEXR, ...), about 1 CPU-s an object of a
// dataset's nine stage commands, while every frame the stages write and read is a PNG our own codec
// handles (io/png_reader.h, io/png_writer.h).
#include <cstddef>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "io/imgcodecs_plugin_abi.h"

// 0: decoded into *out; 1: OpenCV gave an empty image; 2: OpenCV threw, its message in `error`.
GF_PLUGIN_EXPORT int gf_imgcodecs_decode(const unsigned char* bytes, size_t size, int imread_flags, cv::Mat* out,
                                         char* error, size_t error_size) {
  try {
    const cv::Mat wrapped(1, static_cast<int>(size), CV_8U, const_cast<unsigned char*>(bytes));
    *out = cv::imdecode(wrapped, imread_flags);
    return out->empty() ? 1 : 0;
  } catch (const cv::Exception& e) {
    if (error_size) {
      std::strncpy(error, e.err.c_str(), error_size - 1);
      error[error_size - 1] = '\0';
    }
    return 2;
  }
}
