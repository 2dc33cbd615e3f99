// Decoding images that are not on our PNG codec's fast path (io/png_reader.h): JPEG, other PNG
// layouts, PBM/PGM masks, converting reads. OpenCV's decoders do it, from libgf_imgcodecs.so beside the
// executable, loaded on first use so that the commands that never meet such an image (every stage of a
// rendered dataset) do not pay for loading OpenCV's codecs.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <string_view>

namespace gf {

/// cv::imdecode(bytes, imread_flags), as OpenCV gives it: an empty Mat when OpenCV cannot decode the
/// bytes, with OpenCV's own message in `error` when it threw. Thread-safe. The flags are
/// cv::IMREAD_* (opencv2/imgcodecs.hpp: its constants, no link to the library).
/// @throws Error when libgf_imgcodecs.so cannot be found or loaded.
cv::Mat DecodeWithOpenCv(std::string_view bytes, int imread_flags, std::string* error = nullptr);

}  // namespace gf
