#include "io/image_decode.h"

#include "io/imgcodecs_plugin_abi.h"

namespace gf {

cv::Mat DecodeWithOpenCv(std::string_view bytes, int imread_flags, std::string* error) {
  static const auto decode =
      GF_PLUGIN_FN("libgf_imgcodecs.so", gf_imgcodecs_decode, "decoding this image (OpenCV's codecs)");
  cv::Mat out;
  char message[512] = {0};
  const int code = decode(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), imread_flags, &out,
                          message, sizeof message);
  if (code != 0) out.release();
  if (error) *error = code == 2 ? message : "";
  return out;
}

}  // namespace gf
